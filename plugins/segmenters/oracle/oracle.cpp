// Registers the plugin; the model and its documentation are in oracle.h.
#include "oracle.h"

NBV_SEGMENTER_PLUGIN(nbv::Oracle, "oracle", "1.0.0",
                     "ground-truth labels with a configurable confidence, the rest spread evenly")
