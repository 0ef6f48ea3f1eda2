# LCM 1.3.1's lcm-gen decodes boolean arrays in Python as map(bool, ...), a one-shot iterator in
# Python 3 (no len(), no indexing, and encode() of the decoded message fails). Later LCM
# releases emit list(map(bool, ...)); do the same. Usage: cmake -DDIR=<python dir> -P this.
file(GLOB files ${DIR}/headcal/*.py)
foreach(f ${files})
  file(READ ${f} text)
  string(REGEX REPLACE "= map\\(bool, ([^\n]*)\\)\n" "= list(map(bool, \\1))\n" fixed "${text}")
  if(NOT fixed STREQUAL text)
    file(WRITE ${f} "${fixed}")
  endif()
endforeach()
