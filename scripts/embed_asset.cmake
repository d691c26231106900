# cmake -DIN=<file.xml> -DOUT=<file.cpp> -DSYMBOL=<name> -P embed_asset.cmake
# Writes a C++ source defining `std::string_view curio::assets::<SYMBOL>()` returning the file's text,
# so the curio binary carries its MJCF models and runs from any directory.
file(READ "${IN}" content)
string(FIND "${content}" ")curio_xml\"" bad)
if(NOT bad EQUAL -1)
  message(FATAL_ERROR "${IN} contains the raw-string delimiter")
endif()
file(WRITE "${OUT}.tmp" "// generated from ${IN}; do not edit\n#include <string_view>\nnamespace curio::assets {\nstd::string_view ${SYMBOL}() {\n  static constexpr char text[] = R\"curio_xml(${content})curio_xml\";\n  return {text, sizeof(text) - 1};\n}\n}  // namespace curio::assets\n")
file(COPY_FILE "${OUT}.tmp" "${OUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUT}.tmp")
