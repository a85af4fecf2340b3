# hal/: the only code that touches the OS. Thin, no protocol or robot knowledge.
add_subdirectory(can)
add_subdirectory(serial)
add_subdirectory(os)
