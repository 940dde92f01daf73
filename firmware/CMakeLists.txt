# firmware: GPIO lines (gpio/), board files (board/), the trigger sequencer (sequencer/)
add_subdirectory(gpio)
add_subdirectory(board)
add_subdirectory(sequencer)
