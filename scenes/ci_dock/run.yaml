# nbv-bench run configuration: the small CI dock, three cameras, oracle segmenter, Bircher gain,
# receding-horizon RRT. Every key is optional except `scene`; `nbv-bench plugins` lists the
# parameters of each plugin section with their defaults.
scene: scene.yaml
seed: 1
steps: 60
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
