# drivers/: wire protocols as pure encode/decode over byte spans. No I/O.
add_subdirectory(xsens_mt)
add_subdirectory(icub_can)
