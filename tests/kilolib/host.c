/* Runs an exported main.c on the host, for tests/kilolib.rs: kilolib's API
 * (kilolib.h here) answered by the test, commands on standard input,
 * answers on standard output, one line each:
 *
 *   row LIGHT N D1 .. DN  ->  the situation row of a light reading in
 *                             1/1024 and N distances in mm
 *   light ADC             ->  the calibrated reading, in 1/1024
 *   robot UID             ->  (re)starts a robot with that kilo_uid: "ok"
 *   step ADC N MM UID ..  ->  N messages (distance, sender), a light ADC
 *                             reading and one control step: "LEFT RIGHT",
 *                             the motor powers the step left set
 *
 * The stub's calibration values are 71 (turn left), 72 (turn right), 73
 * and 74 (straight left, right), so that each motor decision is told apart.
 */
#include <stdio.h>
#include <string.h>

#define main robot_main
#include "main.c"
#undef main

volatile uint32_t kilo_ticks;
volatile uint16_t kilo_tx_period;
uint16_t kilo_uid;
uint8_t kilo_turn_left = 71, kilo_turn_right = 72, kilo_straight_left = 73, kilo_straight_right = 74;
message_rx_t kilo_message_rx;
message_tx_t kilo_message_tx;
message_tx_success_t kilo_message_tx_success;

static int16_t ambient;
static uint8_t motor_left, motor_right;
static void (*robot_loop)(void);

uint16_t message_crc(const message_t *msg) { return msg->type; }
uint8_t estimate_distance(const distance_measurement_t *d) { return (uint8_t)d->low_gain; }
void delay(uint16_t ms) { (void)ms; }
int16_t get_ambientlight(void) { return ambient; }
void set_motors(uint8_t left, uint8_t right)
{
    motor_left = left;
    motor_right = right;
}
void kilo_init(void) {}
void kilo_start(void (*setup)(void), void (*loop)(void))
{
    setup();
    robot_loop = loop;
}

int main(void)
{
    char cmd[16];
    while (scanf("%15s", cmd) == 1) {
        if (!strcmp(cmd, "row")) {
            int light, n;
            uint8_t mm[MAX_HEARD];
            if (scanf("%d %d", &light, &n) != 2 || n < 0 || n > MAX_HEARD)
                return 2;
            for (int k = 0; k < n; k++) {
                int d;
                if (scanf("%d", &d) != 1)
                    return 2;
                mm[k] = (uint8_t)d;
            }
            printf("%u\n", situation_row((int16_t)light, mm, (uint8_t)n));
        } else if (!strcmp(cmd, "light")) {
            int adc;
            if (scanf("%d", &adc) != 1)
                return 2;
            printf("%d\n", light_q10((int16_t)adc));
        } else if (!strcmp(cmd, "robot")) {
            unsigned uid;
            if (scanf("%u", &uid) != 1)
                return 2;
            kilo_uid = (uint16_t)uid;
            kilo_ticks = 0;
            robot_main();
            printf("ok\n");
        } else if (!strcmp(cmd, "step")) {
            int adc, n;
            if (scanf("%d %d", &adc, &n) != 2)
                return 2;
            for (int k = 0; k < n; k++) {
                int mm, uid;
                if (scanf("%d %d", &mm, &uid) != 2)
                    return 2;
                message_t m;
                memset(&m, 0, sizeof m);
                m.data[0] = (uint8_t)(uid & 0xff);
                m.data[1] = (uint8_t)(uid >> 8);
                distance_measurement_t d = {(int16_t)mm, 0};
                kilo_message_rx(&m, &d);
            }
            ambient = (int16_t)adc;
            kilo_ticks += CONTROL_PERIOD_TICKS;
            robot_loop();
            printf("%u %u\n", motor_left, motor_right);
        } else {
            return 2;
        }
        fflush(stdout);
    }
    return 0;
}
