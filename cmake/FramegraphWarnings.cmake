# One place that sets warnings (and sanitizers) for every project target.
# Generated and third-party code does not go through this function, so -Werror only hits our code.
function(framegraph_set_warnings target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
    -Woverloaded-virtual -Wconversion -Wsign-conversion -Wnull-dereference -Wdouble-promotion
    -Wformat=2 -Wimplicit-fallthrough)
  if(FRAMEGRAPH_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(FRAMEGRAPH_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=${FRAMEGRAPH_SANITIZE} -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=${FRAMEGRAPH_SANITIZE})
  endif()
endfunction()
