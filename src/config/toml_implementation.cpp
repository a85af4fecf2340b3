// toml++'s parser compiled here (GAZESTAB_TOML_FROM_SOURCE, sanitizer and fuzzing builds) instead
// of linked from Debian's libtomlplusplus, so UBSan sees its TOML_UNREACHABLE and, without
// NDEBUG, its TOML_ASSERT_ASSUME are assertions.
#define TOML_IMPLEMENTATION
#include <toml++/toml.h>
