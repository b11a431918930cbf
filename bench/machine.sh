# Sourced by the benchmarks: prints the "machine:" line every benchmark starts with.
machine_line() {
  echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores$*"
}
