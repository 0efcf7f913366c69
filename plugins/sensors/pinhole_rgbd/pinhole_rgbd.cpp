// Registers the plugin; the model and its documentation are in pinhole_rgbd.h.
#include "pinhole_rgbd.h"

NBV_SENSOR_MODEL_PLUGIN(
    nbv::PinholeRgbd, "pinhole_rgbd", "1.0.0",
    "pinhole RGB-D camera: axial depth noise; Hornung or axial Gaussian inverse model")
