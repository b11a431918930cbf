#!/usr/bin/env bash
# One binary for every x86-64 CPU: no AVX (VEX or EVEX) instruction outside
# the span kernels built for AVX2 and AVX-512 (their namespaces ::avx2:: and
# ::avx512::, and spanKernelAvx2 / spanKernelAvx512). Such an instruction
# elsewhere (an inline function of an AVX build merged into the baseline
# code, say) would end the program with SIGILL on an older CPU. Disassembles
# the binary given (default build/tetvr) and fails naming the functions.
#   scripts/check-isa.sh [BINARY]
set -euo pipefail
bin=${1:-build/tetvr}
[ "$(uname -m)" = x86_64 ] || { echo "check-isa: not x86-64, nothing to check"; exit 0; }
objdump -d -C --no-show-raw-insn "$bin" | awk '
  /^[0-9a-f]+ <.*>:$/ { fn = substr($0, index($0, "<") + 1); sub(/>:$/, "", fn); next }
  /^ +[0-9a-f]+:\t/ {
    split($0, parts, "\t"); insn = parts[2]
    if (insn ~ /^v[a-z]/ || insn ~ /%[yz]mm/) {
      if (fn ~ /::avx2::|::avx512::|spanKernelAvx2|spanKernelAvx512/) { ok[fn] = 1 } else { bad[fn]++ }
    }
  }
  END {
    n = 0; for (f in ok) n++
    m = 0; for (f in bad) { m++; if (m <= 20) print "check-isa: AVX outside the AVX kernels: " f " (" bad[f] " instructions)" }
    if (m) { print "check-isa: FAILED: " m " function(s)"; exit 1 }
    if (n == 0) { print "check-isa: FAILED: no AVX kernel found (is this the portable build?)"; exit 1 }
    print "check-isa: passed (" n " functions of the AVX kernels use AVX; none elsewhere)"
  }'
