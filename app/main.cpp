#include <cstdio>
int main() { std::puts("centridem"); return 0; }
