# Example firmware loop. `make run` builds and runs it on the host, `make arm` builds it for a
# Cortex-M4F with arm-none-eabi-gcc (newlib's nosys specs stand in for a board support package).
MMSGEN ?= mmsgen
MODEL  ?= ../../models/bicycle_benchmark.yaml
BUILD  ?= $(CURDIR)/build
CC     ?= cc
ARMCC  ?= arm-none-eabi-gcc
CFLAGS := -std=c99 -Wall -Wextra -Wpedantic -Werror -Wdouble-promotion -O2 -fno-tree-loop-distribute-patterns
ARM    := -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard

.PHONY: run arm clean

$(BUILD)/bike.c $(BUILD)/bike.h: $(MODEL)
	$(MMSGEN) generate $(MODEL) -o $(BUILD) --prefix bike --real float -q

$(BUILD)/loop_host: main.c gains.h $(BUILD)/bike.c
	$(CC) $(CFLAGS) -DHOST -I$(BUILD) main.c $(BUILD)/bike.c -lm -o $@

$(BUILD)/loop_open: main.c gains.h $(BUILD)/bike.c
	$(CC) $(CFLAGS) -DHOST -DOPEN_LOOP -I$(BUILD) main.c $(BUILD)/bike.c -lm -o $@

$(BUILD)/loop.elf: main.c gains.h $(BUILD)/bike.c
	$(ARMCC) $(ARM) $(CFLAGS) -I$(BUILD) main.c $(BUILD)/bike.c --specs=nosys.specs -lm -o $@
	arm-none-eabi-size $@

run: $(BUILD)/loop_host
	$(BUILD)/loop_host

arm: $(BUILD)/loop.elf

clean:
	rm -rf $(BUILD)
