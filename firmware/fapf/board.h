/* The board's link and safety logic, free of hardware: frames in, motor outputs and frames out.
   The sketch feeds received bytes and sensor readings and applies pwm_right/pwm_left to the pins. */
#ifndef FAPF_BOARD_H
#define FAPF_BOARD_H

#include <stddef.h>
#include <stdint.h>

#include "frame.h"
#include "ir.h"
#include "nav.h"
#include "odometry.h"
#include "params.h"

#ifdef __cplusplus
extern "C" {
#endif

#define BOARD_PERIOD_MS 50 /* control period: odometry, outputs and one telemetry frame */
#define BOARD_TX_SIZE 256  /* outgoing byte queue; a frame that does not fit is dropped and counted */

typedef struct {
    int32_t enc_right, enc_left; /* encoder counts since reset */
    uint16_t ir_mv[IR_COUNT];    /* sensor voltages, S1 front, S2-S3 right, S4-S5 left */
} board_inputs_t;

typedef struct {
    frame_parser_t rx;
    uint8_t tx[BOARD_TX_SIZE];
    uint16_t tx_head, tx_len; /* ring buffer: next byte to send, bytes queued */
    uint16_t tx_seq, last_rx_seq; /* last_rx_seq: the last accepted of this connection */
    uint16_t entropy, salt, connections; /* connection nonces (board.c, next_nonce) */
    uint8_t fresh_handshake; /* no ESTOP since this connection's HELLO: CLEAR_ESTOP allowed */
    uint16_t err_version, err_rejected, tx_dropped;
    uint8_t mode, flags;
    int16_t pwm_right, pwm_left; /* what the pins should output, -255..255 */
    uint32_t now_ms, last_valid_ms;
    float params[PARAM_COUNT];
    float goal_x, goal_y;
    pose_t pose;
    float metres_per_count, inv_track; /* from the robot parameters */
    int32_t enc_right, enc_left; /* counts at the last control step */
    uint16_t ir_mm[IR_COUNT];
    nav_t nav;         /* FAPF-FC in MODE_ONBOARD */
    uint8_t flc_stale;        /* an FLC shape parameter changed since the tables were built */
    uint8_t watchdog_restart; /* the next poll restarts the watchdog window (after a build) */
} board_t;

/* Resets everything and queues a HELLO_REPLY that announces the (re)boot. */
void board_init(board_t *b, uint32_t now_ms);

/* Mixes noise into the pool the connection nonces are drawn from: the sketch stirs in the arrival
   time of received bytes in microseconds and the ADC readings. */
void board_stir(board_t *b, uint16_t noise);

/* One received byte; a completed valid frame is acted on and answered at once. */
void board_receive(board_t *b, uint8_t byte, uint32_t now_ms);

/* Every loop pass: the link watchdog. */
void board_poll(board_t *b, uint32_t now_ms);

/* Every BOARD_PERIOD_MS: odometry, IR distances, in ONBOARD mode FAPF-FC (the motor outputs),
   and a telemetry frame. */
void board_control_step(board_t *b, const board_inputs_t *in, uint32_t now_ms);

/* Moves up to max queued bytes to dst for the UART; returns how many. */
size_t board_tx_take(board_t *b, uint8_t *dst, size_t max);

#ifdef __cplusplus
}
#endif

#endif
