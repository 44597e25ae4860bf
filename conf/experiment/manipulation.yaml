# @package _global_
# Issue 23: skills learnt in task frames on robosuite's Lift, Stack and Door with the UR5e.
# For each task the same recorded demonstrations train every learner; each skill runs at
# unseen object placements (fixed env seeds) and robosuite's own _check_success() scores it.
# The run dir gets summary.md (success rate per task and learner with a Wilson 95 % interval,
# fit and generation times), episodes.csv, trajectories.npz (executed joint angles) and
# videos/<task>.gif (docs/manipulation.md).
#   lfdkit experiment=manipulation
#   lfdkit experiment=manipulation manipulation.tasks=[lift] manipulation.learners=[mean] manipulation.placements=5
#   lfdkit experiment=manipulation manipulation.demos=recordings/lift.hdf5
# The pipeline's stages (dataset, preprocess, ...) are not used by this experiment.
study: manipulation

manipulation:
  # Of lift, stack, door.
  tasks: [lift, stack, door]
  # Registered learners, each fitted on the same demonstrations (one class per segment).
  learners: [gan, mean, dmp, promp]
  # Parameters per learner (the rest: the learner's defaults, lfdkit plugins NAME). The GAN
  # sees each segment at 64 samples (its default 32 would blur the 90-step approach), adds
  # each segment's mean to its output (template: without it the one network mixes the
  # segments, grasps came out 20-30 cm off) and trains 100 epochs (a fit of 20-50 s
  # per task on 2 shared cores). The latent and its draws are the learner's defaults before
  # the Gaussian latent and 32 draws; generate() returns the densest of the samples' paths
  # (estimate: mode), not their average: Stack 41 and 39 of 50 against 38 and 36 with the
  # mean, on placement seeds 1000-1049 and 2000-2049 (docs/manipulation.md).
  learner_params:
    gan:
      {n_points: 64, epochs: 100, min_epochs: 100, template: true, latent: mixture,
       latent_draws: 8, estimate: mode}
  # Unseen placements per task: env seeds placement_seed, placement_seed + 1, ...
  placements: 50
  placement_seed: 1000
  # Demonstrations per task (the first that succeeded), recorded at env seeds demo_seed ..
  # unless `demos` names them: a folder holding lift.hdf5 / stack.hdf5 / door.hdf5 (missing
  # ones are recorded into it), or one .hdf5 file (then its own task alone runs).
  n_demos: 10
  demo_seed: 0
  demos: null
  # joblib workers executing the episodes (one thread each).
  n_jobs: 2
  # One GIF per task (the first learner at the first placement), with Pillow.
  video: true
  # Task frames per task (null: lfdkit.manipulation.skill.DEFAULT_FRAMES): one entry per
  # gripper segment of the demonstrations (the command switching open/closed cuts them), the
  # object whose pose at reset the segment moves with: a name, or {position: A,
  # orientation: B}; symmetry_deg: an object's symmetry about the vertical (a cube's 90).
  # Per task: join (path, the default: the difference between where the robot is
  # and where a segment starts fades out with the segment's progress along its path; time:
  # over its duration) and goal (demonstrations, the default: each segment ends at the
  # demonstrations' mean end in its frame; learnt: where the learner's segment ends).
  frames:
    lift:
      segments: [world, world, cube, cube]
      symmetry_deg: {cube: 90}
      join: path
      goal: demonstrations
    stack:
      segments:
        - world
        - world
        - cubeA
        - {position: cubeB, orientation: cubeA}
        - {position: cubeB, orientation: cubeA}
      symmetry_deg: {cubeA: 90, cubeB: 90}
      join: path
      goal: demonstrations
    door:
      segments: [world, world, handle, handle]
      join: path
      goal: demonstrations
