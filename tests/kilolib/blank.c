/* The smallest kilolib program (kilolib's blank.c does as much): what a
 * program costs before its own code, to subtract from an exported one's
 * size. */
#include "kilolib.h"

static void setup(void) {}
static void loop(void) {}

int main(void)
{
    kilo_init();
    kilo_start(setup, loop);
    return 0;
}
