# Arduino Mega 2560 build with Debian's avr-gcc and Arduino core (arduino-mk).
# The portable code in ../fapf is compiled as a user library named "fapf".
BOARD_TAG = mega
BOARD_SUB = atmega2560
ARDUINO_DIR = /usr/share/arduino
USER_LIB_PATH := $(realpath ..)
ARDUINO_LIBS = fapf
TARGET = fapf_mega
# Debian's Arduino core needs this with Debian's gcc-avr (../../shared/DESIGN.md).
CPPFLAGS += -DDECIMAL_DIG=17
CFLAGS_STD = -std=gnu99
# Optimisation stays arduino-mk's -Os: Debian's avr-gcc 5.4 at -O3 miscompiles board_init (it takes
# r31 as a scratch register while Z = r31:r30 holds a pointer), which then reads outside RAM, and
# simavr stops the CPU (sim/harness.c reports the PC).

include /usr/share/arduino/Arduino.mk
