// Registers the plugin; the model and its documentation are in confusion.h.
#include "confusion.h"

NBV_SEGMENTER_PLUGIN(nbv::ConfusionSegmenter, "confusion", "1.0.0",
                     "labels sampled from a configured confusion matrix: a segmenter of known "
                     "accuracy")
