# @package _global_
# No experiment preset: the plain run described by the other groups.
