# The random-search baseline (plugins/learners/random_search.py); every default is the schema's (RandomSearchConfig).
defaults:
  - base_random_search
  - _self_
plugin: random_search
