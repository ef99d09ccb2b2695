// The `fibershear` command. The commands are being written (issue 2); this entry point only
// reports the version until then.
#include <cstdio>

int main() {
    std::puts("fibershear 0.1.0");
    return 0;
}
