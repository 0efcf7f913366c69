# nbv-bench run configuration: the paper's default experiment in the shipyard (Section 4.2):
# three cameras (M3: front ZED 2, left and right ZED mini), axial noise lambda_a = 0.005, oracle
# segmenter, Bircher gain, receding-horizon RRT, T = 2000 steps, P_occ = 0.7. A full run is long;
# for a quick look pass `--steps 100` (see README.md). `nbv-bench plugins` lists every plugin
# parameter with its default.
scene: scene.yaml
seed: 1
steps: 2000             # T of the paper
rig: M3                 # M1, M3, M5, or {cameras: [...]}
map:
  resolution: 0.4       # m
  occupied_threshold: 0.7
uav:
  radius: 0.5           # m, collision sphere of the Bullet referee (the planner has its own, >=)
  speed: 1.0            # m/s
  yaw_rate: 0.75        # rad/s
fusion:
  pixel_stride: 1       # fuse every pixel
view_gain:
  ray_stride: 8         # gain rays: one per 8 x 8 pixel block
sensor:
  type: pinhole_rgbd
  noise: axial
  lambda: 0.005
segmenter:
  type: oracle
  confidence: 0.9
gain:
  type: bircher
planner:
  type: rrt_nbv
  initial_iterations: 30  # tree nodes before the best branch is taken (the plugin's default is 15)
  gain_range: 15.0      # m, the ZED mini's depth range (the ZED 2 reaches 20 m)
  extension_range: 3.0  # m, longest tree edge: corridors beside the hull are 3-6 m wide
  uav_radius: 0.6       # m, map collision sphere, above the referee's 0.5 m
