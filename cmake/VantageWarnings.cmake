# One interface target carrying the project's warnings and (optionally) sanitizers.
add_library(vantage_warnings INTERFACE)
add_library(vantage::warnings ALIAS vantage_warnings)
target_compile_options(vantage_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
if(VANTAGE_SANITIZE)
  target_compile_options(vantage_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(vantage_warnings INTERFACE -fsanitize=address,undefined)
endif()
