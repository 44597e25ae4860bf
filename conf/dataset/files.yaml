# A folder of your own demonstrations (.csv with an x,y[,z][,t] header, .npy, .npz); see README.
name: files
path: ???
units: unit
rate_hz: 100.0
label: null
