# No generalisation stage.
name: none
