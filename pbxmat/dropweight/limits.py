"""The drop-weight model's input limits, apart from the model so that the command line reads
them without importing it [SI]."""

#: the largest impact velocity the column accepts [m/s] (drop-weight tests stay far below)
MAX_VELOCITY = 50.0
#: the longest simulated time the column accepts [s] (a drop-weight pulse lasts about 0.3 ms)
MAX_DURATION = 5e-3
