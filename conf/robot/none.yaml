# No robot: nothing is executed.
name: none
