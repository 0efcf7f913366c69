#include <cstdio>
int main() { std::puts("nbv-bench: under construction"); return 0; }
