# No generalisation stage.
name: none
start: null
goal: null
via_points: []
