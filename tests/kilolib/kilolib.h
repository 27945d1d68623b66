/* kilolib's API as its documentation gives it (github.com/acornejo/kilolib,
 * kilolib.h, message.h, message_crc.h), declarations only, written for the
 * tests: an exported program compiles against it for the ATmega328P and on
 * the host. kilolib itself is not here; a user links the real library.
 */
#ifndef KILOLIB_H
#define KILOLIB_H

#include <stdint.h>

/* message.h */
typedef enum {
    NORMAL = 0,
    GPS,
    BOOT = 0x80,
    BOOTPGM_PAGE,
    BOOTPGM_SIZE,
    RESET,
    SLEEP,
    WAKEUP,
    CHARGE,
    VOLTAGE,
    RUN,
    READUID,
    CALIB,
} message_type_t;

typedef struct {
    uint8_t data[9]; /* payload */
    uint8_t type;    /* message_type_t */
    uint16_t crc;    /* message_crc() of the rest */
} message_t;

/* message_crc.h */
uint16_t message_crc(const message_t *msg);

/* kilolib.h */
#define RGB(r, g, b) ((r) & 3) | (((g) & 3) << 2) | (((b) & 3) << 4)

typedef struct {
    int16_t low_gain;  /* 10-bit signal strength, low gain */
    int16_t high_gain; /* and high gain */
} distance_measurement_t;

typedef void (*message_rx_t)(message_t *, distance_measurement_t *d);
typedef message_t *(*message_tx_t)(void);
typedef void (*message_tx_success_t)(void);

extern volatile uint32_t kilo_ticks;     /* about 32 a second */
extern volatile uint16_t kilo_tx_period; /* message period, timer cycles */
extern uint16_t kilo_uid;
extern uint8_t kilo_turn_left;
extern uint8_t kilo_turn_right;
extern uint8_t kilo_straight_left;
extern uint8_t kilo_straight_right;
extern message_rx_t kilo_message_rx;
extern message_tx_t kilo_message_tx;
extern message_tx_success_t kilo_message_tx_success;

uint8_t estimate_distance(const distance_measurement_t *d); /* mm */
void delay(uint16_t ms);
uint8_t rand_hard(void);
uint8_t rand_soft(void);
void rand_seed(uint8_t seed);
int16_t get_ambientlight(void); /* 0..1023, -1 when the ADC is busy */
int16_t get_voltage(void);
int16_t get_temperature(void);
void set_motors(uint8_t left, uint8_t right);
void spinup_motors(void);
void set_color(uint8_t color);
void kilo_init(void);
void kilo_start(void (*setup)(void), void (*loop)(void));

#endif
