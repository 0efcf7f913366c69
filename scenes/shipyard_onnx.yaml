# Segmenter evaluation and runs with the shipped ONNX model: `nbv-bench segeval` this file over a
# dataset folder (see README "Segmenters"), or `nbv-bench run` it for the loop with the DNN in it.
scene: shipyard/scene.yaml
seed: 1
steps: 100
rig: M3
render:
  style: A              # the loop's RGB look (A = training style, B = the domain-gap style)
planner:
  type: rrt_nbv
  gain_range: 15.0
  extension_range: 3.0
  uav_radius: 0.6
segmenter:
  type: onnx            # model: shipped:shipyard_bisenet (default); see `nbv-bench plugins`
