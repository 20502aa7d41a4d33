# arm HTM model config: input fields (bit order), predicted field, horizons
model:
  fields:
  - name: elbow.position
    minval: 0.22731933593749998
    maxval: 1.1205810546875
    n: 371
    w: 21
  - name: biceps_longus.motor_position
    minval: 0.015464305877685547
    maxval: 0.017341136932373047
    n: 254
    w: 21
  predicted_field: elbow.position
  steps:
  - 1
  - 2
  - 3
  - 4
  - 5
  - 6
  - 7
  - 8
  - 9
  - 10
  predictor_bucket_width: 7
  classifier_alpha: 0.001423
  sp_seed: 1956
  tm_seed: 1960
  tm: backtracking
about:
  written_by: arm_field_search
  recording: bags/arm_handshake
  target: elbow.position
  horizon_steps: 10
  window_s: 60.0
  seed: 0
  score_percent_of_range: 2.127
  evaluations: 148
  sprints:
  - sprint: 1
    fields:
    - elbow.position
    score: 13.498
  - sprint: 2
    pairs:
      biceps_brevis.motor_position: 2.792
      biceps_longus.motor_position: 2.911
      cuff_medial.motor_position: 3.005
      biceps_brevis.motor_velocity: 3.084
      cuff_anteromedial.motor_velocity: 3.114
      cuff_anterolateral.motor_velocity: 3.118
      cuff_posteromedial.motor_velocity: 3.216
      triceps.motor_velocity: 3.285
      triceps.motor_position: 3.332
      elbow.velocity: 3.397
      cuff_posterior.motor_velocity: 3.413
      cuff_posterolateral.motor_velocity: 3.5
      cuff_lateral.motor_position: 3.536
      cuff_anterior.motor_velocity: 3.546
      shoulder_flexion.velocity: 3.552
      biceps_longus.motor_velocity: 3.84
      cuff_anterior.spring_elongation: 3.847
      cuff_posteromedial.force: 3.954
      shoulder_flexion.position: 4.073
      cuff_anterolateral.spring_elongation: 4.081
      cuff_posterior.spring_elongation: 4.112
      cuff_anteromedial.spring_elongation: 4.177
      cuff_posterior.force: 4.185
      cuff_posterolateral.spring_elongation: 4.188
      shoulder_rotation.position: 4.195
      cuff_anterolateral.force: 4.202
      cuff_posterolateral.force: 4.245
      cuff_anterior.force: 4.251
      cuff_medial.motor_velocity: 4.301
      cuff_medial.force: 4.406
      cuff_posteromedial.spring_elongation: 4.443
      cuff_medial.spring_elongation: 4.541
      cuff_anteromedial.force: 4.545
      shoulder_abduction.position: 4.721
      biceps_longus.force: 5.004
      biceps_longus.spring_elongation: 5.15
      biceps_brevis.force: 5.474
      cuff_lateral.motor_velocity: 5.588
      biceps_brevis.spring_elongation: 5.749
      triceps.spring_elongation: 8.184
      triceps.force: 8.639
      cuff_anterolateral.motor_position: 12.073
      cuff_anterior.motor_position: 12.641
      cuff_posteromedial.motor_position: 13.676
      cuff_anteromedial.motor_position: 14.761
      shoulder_abduction.velocity: 17.191
      cuff_posterior.motor_position: 18.893
      shoulder_rotation.velocity: 20.81
      cuff_lateral.force: 21.682
      cuff_lateral.spring_elongation: 22.081
      stimulus_knob.position: 22.226
      cuff_posterolateral.motor_position: 23.029
  - sprint: 3
    tuned_pairs:
      biceps_longus.motor_position: 2.127
      biceps_brevis.motor_position: 2.339
      cuff_medial.motor_position: 2.632
  - sprint: 4
    third_fields:
      biceps_brevis.motor_position: 2.159
      cuff_medial.motor_position: 2.148
