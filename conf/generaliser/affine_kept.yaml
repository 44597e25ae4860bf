# The affine generaliser as eq. 21 reads literally: the third point keeps its distance from the
# chord whatever the chord's new length (the shape flattens or stretches as the chord grows).
defaults:
  - affine
  - _self_

off_chord: kept
