# write_if_changed(FILE CONTENT): writes FILE only when its content differs, so that an unchanged generated source
# does not rebuild its library (used by the embedding scripts run with cmake -P).
function(write_if_changed file content)
  if(EXISTS "${file}")
    file(READ "${file}" old)
    if(old STREQUAL content)
      return()
    endif()
  endif()
  file(WRITE "${file}" "${content}")
endfunction()
