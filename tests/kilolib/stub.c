/* Definitions of kilolib.h's API that do nothing, so that an exported
 * program links for the ATmega328P and its flash and RAM can be measured
 * (tests/kilolib.rs adds what the real kilolib takes). Not a kilolib: a
 * robot runs the real one.
 */
#include "kilolib.h"

volatile uint32_t kilo_ticks;
volatile uint16_t kilo_tx_period;
uint16_t kilo_uid;
uint8_t kilo_turn_left, kilo_turn_right, kilo_straight_left, kilo_straight_right;
message_rx_t kilo_message_rx;
message_tx_t kilo_message_tx;
message_tx_success_t kilo_message_tx_success;

uint16_t message_crc(const message_t *msg) { return msg->type; }
uint8_t estimate_distance(const distance_measurement_t *d) { return (uint8_t)d->low_gain; }
void delay(uint16_t ms) { (void)ms; }
uint8_t rand_hard(void) { return 0; }
uint8_t rand_soft(void) { return 0; }
void rand_seed(uint8_t seed) { (void)seed; }
int16_t get_ambientlight(void) { return 0; }
int16_t get_voltage(void) { return 0; }
int16_t get_temperature(void) { return 0; }
void set_motors(uint8_t left, uint8_t right) { (void)left; (void)right; }
void spinup_motors(void) {}
void set_color(uint8_t color) { (void)color; }
void kilo_init(void) {}

/* Runs setup and the loop a few times, so that the linker keeps both. */
void kilo_start(void (*setup)(void), void (*loop)(void))
{
    setup();
    for (kilo_ticks = 0; kilo_ticks < 100; kilo_ticks++)
        loop();
}
