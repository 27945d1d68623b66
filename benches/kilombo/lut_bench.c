/* The paper's controller as a kilolib program, for Kilombo's headless
 * simulator: the side of benches/kilombo.sh that is not ours.
 *
 * Each robot carries a random LUT of 10 rows of motor powers. Every
 * control step it reads the ambient light, takes the nearest four
 * neighbour distances heard since the last step, computes the situation
 * row of setting NDM (MODEL.md section 5: the mean distance plus 100 times
 * the light deficit, over p_max = 200) and drives with that row. The world
 * matches the one kilobots runs in the same bench: robots at 50 per m^2
 * in a walled square, one light at the centre 0.1 m high with intensity 1
 * (MODEL.md section 3), a 100 mm radio with 1 mm of distance noise, one
 * message per robot per 0.1 s step.
 *
 * Parameters come from kilombo.json (written by the script): the arena
 * side in mm is "displayWidth".
 */
#include <kilombo.h>
#include <math.h>

#define ROWS 10
#define HEARD 4

typedef struct {
    uint8_t lut[2 * ROWS];
    uint8_t heard;
    uint8_t distance[HEARD];
    message_t msg;
} USERDATA;

REGISTER_USERDATA(USERDATA)

static double arena_mm = 1000.0;

/* 1024 exp(-2 d / I), d the 3-D distance in m to a light 0.1 m above the
 * centre, I = 1 (Kilombo clamps the reading to 1023). */
static int16_t light(double x_mm, double y_mm)
{
    double x = x_mm / 1000.0, y = y_mm / 1000.0;
    return (int16_t)(1024.0 * exp(-2.0 * sqrt(x * x + y * y + 0.01)));
}

/* The walls: a robot beyond them is pushed back inside. */
static int16_t walls(double x, double y, double *push_x, double *push_y)
{
    double lim = arena_mm / 2.0 - 17.0;
    *push_x = x > lim ? lim - x : (x < -lim ? -lim - x : 0.0);
    *push_y = y > lim ? lim - y : (y < -lim ? -lim - y : 0.0);
    return *push_x != 0.0 || *push_y != 0.0;
}

/* Keeps the nearest four distances heard since the last step, ascending. */
static void message_rx(message_t *m, distance_measurement_t *d)
{
    (void)m;
    uint8_t mm = estimate_distance(d);
    uint8_t n = mydata->heard;
    if (n == HEARD && mm >= mydata->distance[HEARD - 1])
        return;
    int slot = n < HEARD ? n : HEARD - 1;
    while (slot > 0 && mydata->distance[slot - 1] > mm) {
        mydata->distance[slot] = mydata->distance[slot - 1];
        slot--;
    }
    mydata->distance[slot] = mm;
    if (n < HEARD)
        mydata->heard = n + 1;
}

static message_t *message_tx(void)
{
    return &mydata->msg;
}

static void setup(void)
{
    /* Genes uniform in [0, 1] mapped onto the motors' active band, so
     * that most rows drive (Kilombo's motors turn only between powers of
     * about 67 and 90). */
    for (int g = 0; g < 2 * ROWS; g++)
        mydata->lut[g] = (uint8_t)(60 + rand() % 31);
    mydata->heard = 0;
    mydata->msg.type = NORMAL;
    mydata->msg.crc = message_crc(&mydata->msg);
}

static void loop(void)
{
    double reading = get_ambientlight() / 1024.0;
    double distance = 100.0; /* alone: the worst mean distance */
    if (mydata->heard > 0) {
        double sum = 0.0;
        for (int k = 0; k < mydata->heard; k++)
            sum += mydata->distance[k];
        distance = sum / mydata->heard;
    }
    double p = distance + 100.0 * (1.0 - reading);
    int row = (int)(ROWS * p / 200.0);
    row = row < 0 ? 0 : (row > ROWS - 1 ? ROWS - 1 : row);
    set_motors(mydata->lut[2 * row], mydata->lut[2 * row + 1]);
    mydata->heard = 0;
}

static void global_setup(void)
{
    extern int tx_period_ticks;
    /* kilo_ticks runs at 31 a second: a message every 3 of them is about
     * one per 0.1 s step, the rate of the model's radio. */
    tx_period_ticks = 3;
    arena_mm = get_int_param("displayWidth", 1000);
}

int main(void)
{
    kilo_init();
    kilo_message_rx = message_rx;
    kilo_message_tx = message_tx;
    SET_CALLBACK(lighting, light);
    SET_CALLBACK(obstacles, walls);
    SET_CALLBACK(global_setup, global_setup);
    kilo_start(setup, loop);
    return 0;
}
