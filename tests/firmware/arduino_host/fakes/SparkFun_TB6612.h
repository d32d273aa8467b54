// SparkFun_TB6612.h (fake, host): the SparkFun TB6612FNG library's Motor, as its .cpp does it
// (drive -> STBY high, direction pins, analogWrite(PWM, speed)). Our board layer no longer uses
// it; the fake lets the harness build the board layer of commit 380a47c, whose motor bug it
// shows (tests/firmware/arduino_host/README.md).
#pragma once
#include "Arduino.h"

class Motor {
public:
    Motor(int in1, int in2, int pwm, int offset, int stby) : in1_(in1), in2_(in2), pwm_(pwm), offset_(offset), stby_(stby)
    {
        pinMode((uint32_t)in1, OUTPUT);
        pinMode((uint32_t)in2, OUTPUT);
        pinMode((uint32_t)pwm, OUTPUT);
        pinMode((uint32_t)stby, OUTPUT);
    }
    void drive(int speed)
    {
        digitalWrite((uint32_t)stby_, HIGH);
        speed *= offset_;
        digitalWrite((uint32_t)in1_, speed >= 0 ? HIGH : LOW);
        digitalWrite((uint32_t)in2_, speed >= 0 ? LOW : HIGH);
        analogWrite((uint32_t)pwm_, (uint32_t)(speed >= 0 ? speed : -speed));
    }
    void brake()
    {
        digitalWrite((uint32_t)in1_, HIGH);
        digitalWrite((uint32_t)in2_, HIGH);
        analogWrite((uint32_t)pwm_, 0);
    }
    void standby() { digitalWrite((uint32_t)stby_, LOW); }

private:
    int in1_, in2_, pwm_, offset_, stby_;
};
