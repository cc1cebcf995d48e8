"""Localization (thesis sections 2.3 and 2.5): Monte-Carlo localization (``mcl``, Algorithm 8) with its
measurement models (kind ``measurement``: landmark bearings, IR bumpers, the laser likelihood field),
the EKF baseline (``ekf``), and the ``localization`` runner of thesis Table 2.1."""

from framework.hookspecs import hookimpl
from plugins.localizers.ekf import EKFConfig, EKFLocalizer
from plugins.localizers.mcl import MCLConfig, MonteCarloLocalizer
from plugins.localizers.measurement import (
    IRBumpers,
    IRBumpersConfig,
    LandmarkBearings,
    LandmarkBearingsConfig,
    LaserFieldConfig,
    LaserLikelihoodField,
    MeasurementModel,
)


@hookimpl
def register_kinds(register):
    register("measurement", MeasurementModel)


@hookimpl
def register_components(register):
    register(
        "localizer",
        "mcl",
        MonteCarloLocalizer,
        MCLConfig,
        "Monte-Carlo localization (thesis Alg. 8): odometry motion model, fused measurement models, "
        "low-variance resampling; global start, augmented-MCL recovery, KLD-adaptive size",
    )
    register(
        "localizer",
        "ekf",
        EKFLocalizer,
        EKFConfig,
        "EKF localization on landmark bearings (filterpy), from a known start: the baseline",
    )
    register(
        "measurement",
        "landmark_bearings",
        LandmarkBearings,
        LandmarkBearingsConfig,
        "bearings to coloured landmarks from the camera (no distance), Gaussian with a floor",
    )
    register(
        "measurement",
        "ir_bumpers",
        IRBumpers,
        IRBumpersConfig,
        "IR proximity sensors as bumpers against the map's distance field",
    )
    register(
        "measurement",
        "laser_field",
        LaserLikelihoodField,
        LaserFieldConfig,
        "laser likelihood field: beam end points scored by their distance to the nearest wall",
    )
