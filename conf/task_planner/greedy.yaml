# The thesis' search order alone: nearest waste while there is room, else nearest collector.
plugin: greedy
