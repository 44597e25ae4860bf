# Demonstrations passed to the learner as they are (no augmentation).
name: raw
