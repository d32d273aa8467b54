// board_libs.h (Arduino): every Arduino core and library header the board layer uses, included in
// one place. The core's own headers (api/Interrupts.h, api/HardwareSPI.h) trip our -Wshadow; the
// pragma keeps that warning for our code while not reporting theirs (we do not own them).
#pragma once
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wshadow"
#include <Arduino.h>
#include <Adafruit_MPR121.h>
#include <Adafruit_SleepyDog.h>
#include <FlashStorage.h>
#include <WiFiNINA.h>
#include <WiFiUdp.h>
#include <Wire.h>
#include <utility/wifi_drv.h>
#pragma GCC diagnostic pop
