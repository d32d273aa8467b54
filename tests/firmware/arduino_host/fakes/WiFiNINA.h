// WiFiNINA.h (fake, host): WiFiNINA 1.8.14's WiFi object as the board layer uses it.
#pragma once
#include "Arduino.h"

enum wl_status_t : uint8_t {
    WL_NO_MODULE = 255,
    WL_IDLE_STATUS = 0,
    WL_NO_SSID_AVAIL,
    WL_SCAN_COMPLETED,
    WL_CONNECTED,
    WL_CONNECT_FAILED,
    WL_CONNECTION_LOST,
    WL_DISCONNECTED,
};

class WiFiClass {
public:
    uint8_t status();  // WiFiDrv::getConnectionStatus: one SPI round trip (the first: SpiDrv::begin)
    int disconnect();  // WiFiDrv::disconnect: one SPI command
};
extern WiFiClass WiFi;
