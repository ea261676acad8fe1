# flatquat: the paper's controller as a Crazyflie out-of-tree controller (see the repository's README).
#
#   make CRAZYFLIE_BASE=<crazyflie-firmware checkout>     build build/cf2.bin with this controller
#   make cload CRAZYFLIE_BASE=...                         flash over the radio
# then set the parameter stabilizer.controller to 6 (out of tree; it is also the boot default with this app).
#
# The firmware's build (tools/make/oot.mk) runs in CRAZYFLIE_BASE and compiles the Kbuild objects of this folder;
# EXTRA_CFLAGS lets it find the controller core and the generated C of this repository.

# Default: a crazyflie-firmware checkout next to this repository.
CRAZYFLIE_BASE ?= $(abspath $(CURDIR)/../../../crazyflie-firmware)

FLATQUAT_ROOT := $(abspath $(CURDIR)/../..)
EXTRA_CFLAGS += -I$(FLATQUAT_ROOT)/firmware_shim/core -I$(FLATQUAT_ROOT)/generated_c

# oot.mk defaults OOT to $(PWD), which is the caller's directory under `make -C`: use this folder.
OOT := $(CURDIR)
OOT_CONFIG := $(CURDIR)/app-config

ifeq ($(wildcard $(CRAZYFLIE_BASE)/tools/make/oot.mk),)
$(error CRAZYFLIE_BASE=$(CRAZYFLIE_BASE) is not a crazyflie-firmware checkout (no tools/make/oot.mk): \
  make firmware CRAZYFLIE_BASE=<crazyflie-firmware checkout>)
endif
# The submodules the firmware's build compiles (its .gitmodules; vendor/cmock and vendor/unity are for its unit
# tests only): an empty one would fail deep in kbuild, so say which and how to get them first.
FW_SUBMODULES := vendor/CMSIS vendor/FreeRTOS vendor/libdw1000
FW_MISSING := $(strip $(foreach m,$(FW_SUBMODULES),$(if $(wildcard $(CRAZYFLIE_BASE)/$(m)/*),,$(m))))
ifneq ($(FW_MISSING),)
$(error CRAZYFLIE_BASE=$(CRAZYFLIE_BASE) lacks the submodules $(FW_MISSING): \
  git -C $(CRAZYFLIE_BASE) submodule update --init --recursive)
endif
include $(CRAZYFLIE_BASE)/tools/make/oot.mk
