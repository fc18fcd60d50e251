#include <cstdio>
int main() { std::puts("esam"); return 0; }
