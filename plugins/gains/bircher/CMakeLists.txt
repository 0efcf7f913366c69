nbv_bench_plugin(nbv_gain_bircher bircher.cpp)
