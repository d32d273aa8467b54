// utility/wifi_drv.h (fake, host): the two non-blocking WiFiNINA driver calls the board layer
// uses to start an association.
#pragma once
#include "../WiFiNINA.h"

class WiFiDrv {
public:
    static int8_t wifiSetNetwork(const char *ssid, uint8_t ssid_len);
    static int8_t wifiSetPassphrase(const char *ssid, uint8_t ssid_len, const char *passphrase, const uint8_t len);
};
