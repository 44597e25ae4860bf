# Affine generalisation (paper section 3.4, eq. 18-22).
name: affine
# How the third point's distance from the chord follows a change of chord length:
# scaled (default: a similarity map, the shape kept at any size) or kept (eq. 21 taken
# literally, as in the paper: generaliser=affine_kept).
off_chord: scaled
