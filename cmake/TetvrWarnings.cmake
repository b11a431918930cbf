# Warnings as an INTERFACE target, and the floating-point contract: no FMA
# contraction, so that the shared-face depth of two neighbouring cells is
# computed bit for bit the same wherever the expression is inlined.
add_library(tetvr_warnings INTERFACE)
target_compile_options(tetvr_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wno-psabi)
add_library(tetvr_fp INTERFACE)
target_compile_options(tetvr_fp INTERFACE -ffp-contract=off -fno-math-errno)
