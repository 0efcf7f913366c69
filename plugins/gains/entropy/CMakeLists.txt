nbv_bench_plugin(nbv_gain_entropy entropy.cpp)
