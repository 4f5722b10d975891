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

include /usr/share/arduino/Arduino.mk
