# Host builds of the portable firmware code, the simavr harness, and the AVR sketch.
#   make                 everything into build/ (BUILD=dir to change)
#   make host            build/host/libfapf.so (ctypes) and build/host/fuzz_frames (ASan+UBSan)
#   make sim             build/sim/harness
#   make elf             build/mega/fapf_mega.elf via arduino-mk (fapf_mega/Makefile)

BUILD ?= build
override BUILD := $(abspath $(BUILD))
LIB_SRCS := $(wildcard fapf/*.c)
LIB_DEPS := $(LIB_SRCS) $(wildcard fapf/*.h) fapf/params.def
CFLAGS := -std=c99 -Wall -Wextra -Wpedantic -Werror -Ifapf

.PHONY: all host sim elf
all: host sim elf
host: $(BUILD)/host/libfapf.so $(BUILD)/host/fuzz_frames
sim: $(BUILD)/sim/harness
elf:
	$(MAKE) -C fapf_mega OBJDIR=$(BUILD)/mega

$(BUILD)/host/libfapf.so: $(LIB_DEPS) host/exports.c
	@mkdir -p $(@D)
	gcc $(CFLAGS) -O2 -shared -fPIC -o $@ $(LIB_SRCS) host/exports.c -lm

$(BUILD)/host/fuzz_frames: $(LIB_DEPS) host/fuzz_frames.c
	@mkdir -p $(@D)
	gcc $(CFLAGS) -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all \
		-o $@ $(LIB_SRCS) host/fuzz_frames.c -lm

$(BUILD)/sim/harness: sim/harness.c
	@mkdir -p $(@D)
	gcc -std=gnu11 -Wall -Wextra -Werror -O2 -I/usr/include/simavr -o $@ $< \
		-lsimavr -lsimavrparts -lelf -lutil -lpthread
