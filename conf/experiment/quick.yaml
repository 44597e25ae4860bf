# @package _global_
# A look in seconds: the built-in 2D handwriting learned by the mean of its Bezier-augmented
# demonstrations, with no generaliser and no robot (the run lfdkit's tests build on).
#   lfdkit experiment=quick dataset.shape=A
defaults:
  - override /dataset: handwriting
  - override /preprocess: planar
  - override /learner: mean
  - override /generaliser: none
  - override /robot: none
