// The host of the test programs' precompiled header (tests/CMakeLists.txt): nothing of its own.
int main() { return 0; }
