// countershade: command line over the engine. Subcommands: enhance, info.
#include <cstdio>

int main(int argc, char** argv) {
  (void)argc;
  (void)argv;
  std::fprintf(stderr, "countershade: not built yet\n");
  return 2;
}
