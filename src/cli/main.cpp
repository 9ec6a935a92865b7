#include <cstdio>
int main() { std::puts("cavg"); return 0; }
