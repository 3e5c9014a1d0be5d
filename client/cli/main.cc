// framegraph: the command-line tool. Subcommands are wired here; their logic lives in libraries.
#include <cstdio>

int main() {
  std::fputs("framegraph: no subcommands yet\n", stderr);
  return 2;
}
