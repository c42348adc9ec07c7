"""The drop-weight models' input limits, apart from the models so that the command line reads
them without importing them [SI]."""

#: the largest impact velocity the column accepts [m/s] (drop-weight tests stay far below)
MAX_VELOCITY = 50.0
#: the longest simulated time the column accepts [s] (a drop-weight pulse lasts about 0.3 ms)
MAX_DURATION = 5e-3
#: element sizes the rz model accepts [m] (a 1 mm tablet has 10 x 5 elements; 0.05 mm 200 x 100)
ELEMENT_SIZE_RANGE = (0.05e-3, 1.0e-3)
#: default tablet element size of the rz model [m] (docs/model.md section 9.1: 20 x 10 elements)
ELEMENT_SIZE = 0.5e-3
