# Affine generalisation (paper section 3.4, eq. 18-22).
name: affine
# New start and goal [x, y] (or [x, y, z]) in the dataset's units; required.
start: null
goal: null
# Points [[x, y], ...] the trajectory must pass through, in order (dataset units).
via_points: []
# How the third point's distance from the chord follows a change of chord length:
# kept (the paper, eq. 21) or scaled (a similarity map: the shape kept at any size).
off_chord: kept
