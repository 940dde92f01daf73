# firmware: GPIO lines (gpio/), the trigger sequencer (sequencer/), board files (board/)
