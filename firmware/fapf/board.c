#include "board.h"

#include <string.h>

#include "crc16.h"
#include "le.h"
#include "messages.h"

#if MSG_HELLO != FRAME_TYPE_OPEN
#error "HELLO is the frame type that opens a connection (frame.h)"
#endif

static void send(board_t *b, uint8_t type, const uint8_t *payload, uint8_t len)
{
    uint8_t wire[FRAME_MAX_WIRE];
    size_t n = frame_encode(PROTOCOL_VERSION, type, b->tx_seq, 0, payload, len, wire); /* key 0 */
    if (n > (size_t)(BOARD_TX_SIZE - b->tx_len)) {
        b->tx_dropped++; /* never wait for the UART */
        return;
    }
    b->tx_seq++;
    size_t at = (b->tx_head + b->tx_len) % BOARD_TX_SIZE, room = BOARD_TX_SIZE - at;
    size_t first = n < room ? n : room; /* up to the end of the ring, the rest from its start */
    memcpy(b->tx + at, wire, first);
    memcpy(b->tx, wire + first, n - first);
    b->tx_len = (uint16_t)(b->tx_len + n);
}

static void ack(board_t *b, const frame_t *f)
{
    uint8_t p[ACK_LEN];
    le_put16(p, f->seq);
    p[2] = f->type;
    send(b, MSG_ACK, p, ACK_LEN);
}

static void nack(board_t *b, const frame_t *f, uint8_t code, uint8_t detail)
{
    uint8_t p[NACK_LEN];
    le_put16(p, f->seq);
    p[2] = f->type;
    p[3] = code;
    p[4] = detail;
    b->err_rejected++;
    send(b, MSG_NACK, p, NACK_LEN);
}

/* Answers the HELLO of sequence number hello_seq (0 and nonce 0: the boot announcement). */
static void hello_reply(board_t *b, uint16_t hello_seq)
{
    uint8_t p[HELLO_REPLY_LEN];
    p[0] = PROTOCOL_VERSION;
    p[1] = PARAM_COUNT;
    le_put16(p + 2, BOARD_PERIOD_MS);
    p[4] = FRAME_MAX_PAYLOAD;
    le_put16(p + 5, b->rx.key);
    le_put16(p + 7, hello_seq);
    p[9] = b->flags;
    send(b, MSG_HELLO_REPLY, p, HELLO_REPLY_LEN);
}

void board_stir(board_t *b, uint16_t noise)
{
    uint8_t le[2];
    le_put16(le, noise);
    b->entropy = crc16(b->entropy, le, 2);
}

/* A new connection's nonce, never 0: a bijection (the CRC of two bytes) of salt + count, so no
   nonce repeats within 65535 connections of a boot. The salt is the entropy stirred in until the
   first HELLO, which on hardware varies from boot to boot. */
static uint16_t next_nonce(board_t *b)
{
    uint16_t nonce;
    if (b->connections == 0)
        b->salt = b->entropy;
    do {
        uint8_t le[2];
        le_put16(le, (uint16_t)(b->salt + ++b->connections));
        nonce = crc16(CRC16_INIT, le, 2);
    } while (nonce == 0);
    return nonce;
}

static void stop_motors(board_t *b)
{
    b->mode = MODE_IDLE;
    b->pwm_right = 0;
    b->pwm_left = 0;
}

/* Signed duty in [-1, 1], capped by max_duty, to the 8-bit PWM value. */
static int16_t to_pwm(const board_t *b, float duty)
{
    float cap = b->params[PARAM_MAX_DUTY];
    if (!(duty == duty))
        duty = 0.0f; /* NaN */
    duty = duty > cap ? cap : (duty < -cap ? -cap : duty);
    float v = duty * 255.0f;
    return (int16_t)(v >= 0 ? v + 0.5f : v - 0.5f);
}

static void on_start(board_t *b, const frame_t *f)
{
    uint8_t mode = f->payload[0];
    if (b->flags & FLAG_ESTOP)
        nack(b, f, NACK_STATE, 0);
    else if (mode != MODE_HOST && mode != MODE_ONBOARD)
        nack(b, f, NACK_BAD_VALUE, 0);
    else if (mode == MODE_ONBOARD && !(b->flags & FLAG_GOAL_SET))
        nack(b, f, NACK_STATE, 0); /* nowhere to go */
    else {
        if (mode == MODE_ONBOARD) {
            nav_start(&b->nav, b->params, b->flc_stale);
            /* deaf while it built the tables: the watchdog window starts after them */
            b->watchdog_restart = b->flc_stale;
            b->flc_stale = 0;
        }
        b->flags &= (uint8_t)~FLAG_WATCHDOG;
        b->mode = mode;
        b->pwm_right = b->pwm_left = 0;
        ack(b, f);
    }
}

static void on_wheel_command(board_t *b, const frame_t *f)
{
    if (b->mode != MODE_HOST) {
        nack(b, f, NACK_STATE, 0);
        return;
    }
    b->pwm_right = to_pwm(b, le_getf(f->payload));
    b->pwm_left = to_pwm(b, le_getf(f->payload + 4));
}

/* Constants of the control step that follow from the parameters. */
static void derive(board_t *b)
{
    const float two_pi = 6.2831853f;
    b->metres_per_count = two_pi * b->params[PARAM_WHEEL_RADIUS_M] / b->params[PARAM_COUNTS_PER_REV];
    b->inv_track = 1.0f / (2.0f * b->params[PARAM_HALF_TRACK_M]);
    nav_configure(&b->nav, b->params, 0.001f * BOARD_PERIOD_MS);
}

static void on_set_param(board_t *b, const frame_t *f)
{
    uint8_t index = f->payload[0];
    if (params_set(b->params, index, le_getf(f->payload + 1)) == 0) {
        derive(b);
        b->flc_stale |= index >= PARAM_VELOCITY_E_C3 && index <= PARAM_STEEPNESS;
        ack(b, f);
    }
    else
        nack(b, f, NACK_BAD_VALUE, index);
}

static void on_set_goal(board_t *b, const frame_t *f)
{
    b->goal_x = le_getf(f->payload);
    b->goal_y = le_getf(f->payload + 4);
    b->flags |= FLAG_GOAL_SET;
    ack(b, f);
}

/* A new connection: motors off, a new nonce. The ESTOP latch stays; CLEAR_ESTOP may now release
   it. */
static void on_hello(board_t *b, const frame_t *f)
{
    stop_motors(b);
    b->flags &= (uint8_t)~FLAG_WATCHDOG;
    b->fresh_handshake = 1;
    b->rx.key = next_nonce(b);
    b->last_rx_seq = f->seq;
    hello_reply(b, f->seq);
}

static void on_estop(board_t *b, const frame_t *f)
{
    stop_motors(b);
    b->flags |= FLAG_ESTOP;
    b->fresh_handshake = 0; /* cleared only after the next HELLO */
    ack(b, f);
}

static void on_clear_estop(board_t *b, const frame_t *f)
{
    if (le_get16(f->payload) != b->rx.key)
        nack(b, f, NACK_BAD_VALUE, 0);
    else if (!b->fresh_handshake)
        nack(b, f, NACK_STATE, 0); /* ESTOP in this connection: a new HELLO first */
    else {
        b->flags &= (uint8_t)~FLAG_ESTOP;
        ack(b, f);
    }
}

static void on_set_pose(board_t *b, const frame_t *f)
{
    b->pose.x = le_getf(f->payload);
    b->pose.y = le_getf(f->payload + 4);
    odometry_set_heading(&b->pose, le_getf(f->payload + 8));
    ack(b, f);
}

/* Expected payload length per host message type, or -1 for types the board does not accept. */
static int expected_len(uint8_t type)
{
    switch (type) {
    case MSG_HELLO: case MSG_HEARTBEAT: case MSG_STOP: case MSG_ESTOP: return 0;
    case MSG_WHEEL_COMMAND: case MSG_SET_GOAL: return 8;
    case MSG_SET_PARAM: return 5;
    case MSG_CLEAR_ESTOP: return 2;
    case MSG_START: return 1;
    case MSG_SET_POSE: return 12;
    default: return -1;
    }
}

/* A frame of this connection with a fresh sequence number. */
static void dispatch(board_t *b, const frame_t *f)
{
    switch (f->type) {
    case MSG_HEARTBEAT: break;
    case MSG_WHEEL_COMMAND: on_wheel_command(b, f); break;
    case MSG_SET_GOAL: on_set_goal(b, f); break;
    case MSG_SET_PARAM: on_set_param(b, f); break;
    case MSG_START: on_start(b, f); break;
    case MSG_STOP: stop_motors(b); ack(b, f); break;
    case MSG_ESTOP: on_estop(b, f); break;
    case MSG_SET_POSE: on_set_pose(b, f); break;
    case MSG_CLEAR_ESTOP: on_clear_estop(b, f); break;
    }
}

static void handle(board_t *b, const frame_t *f, uint32_t now_ms)
{
    int want = expected_len(f->type);
    if (f->version != PROTOCOL_VERSION) {
        b->err_version++;
        nack(b, f, NACK_VERSION, PROTOCOL_VERSION);
    }
    else if (want < 0)
        nack(b, f, NACK_UNKNOWN_TYPE, 0);
    else if (f->len != want)
        nack(b, f, NACK_BAD_LENGTH, (uint8_t)want);
    else if (f->type == MSG_HELLO)
        on_hello(b, f);
    else if (b->rx.key == 0)
        nack(b, f, NACK_STATE, 0); /* no connection yet: HELLO first */
    else if (f->seq <= b->last_rx_seq)
        nack(b, f, NACK_SEQUENCE, 0); /* replayed or reordered */
    else {
        b->last_rx_seq = f->seq;
        b->last_valid_ms = now_ms; /* only a fresh frame of this connection feeds the watchdog */
        dispatch(b, f);
    }
}

void board_init(board_t *b, uint32_t now_ms)
{
    memset(b, 0, sizeof *b);
    frame_parser_init(&b->rx);
    params_defaults(b->params);
    derive(b);
    odometry_set_heading(&b->pose, 0.0f);
    b->now_ms = b->last_valid_ms = now_ms;
    for (int i = 0; i < IR_COUNT; i++)
        b->ir_mm[i] = IR_MAX_MM;
    b->flc_stale = 1; /* the FLC tables are built at the first START(ONBOARD) */
    hello_reply(b, 0);
}

void board_receive(board_t *b, uint8_t byte, uint32_t now_ms)
{
    if (frame_parser_feed(&b->rx, byte) == FRAME_OK)
        handle(b, &b->rx.frame, now_ms);
}

void board_poll(board_t *b, uint32_t now_ms)
{
    uint32_t timeout_ms = (uint32_t)(b->params[PARAM_WATCHDOG_S] * 1000.0f);
    b->now_ms = now_ms;
    if (b->watchdog_restart) {
        b->last_valid_ms = now_ms;
        b->watchdog_restart = 0;
    }
    if (b->mode != MODE_IDLE && now_ms - b->last_valid_ms >= timeout_ms) {
        stop_motors(b);
        b->flags |= FLAG_WATCHDOG;
    }
}

static void send_telemetry(board_t *b)
{
    uint8_t p[TELEMETRY_LEN];
    const frame_counters_t *c = &b->rx.count;
    uint16_t counters[9] = {b->last_rx_seq, c->ok, c->oversize, c->cobs, c->length, c->crc,
                            b->err_version, b->err_rejected, b->tx_dropped};
    le_put32(p, b->now_ms);
    le_put32(p + 4, (uint32_t)b->enc_right);
    le_put32(p + 8, (uint32_t)b->enc_left);
    le_putf(p + 12, b->pose.x);
    le_putf(p + 16, b->pose.y);
    le_putf(p + 20, b->pose.theta);
    for (int i = 0; i < IR_COUNT; i++)
        le_put16(p + 24 + 2 * i, b->ir_mm[i]);
    le_put16(p + 34, (uint16_t)b->pwm_right);
    le_put16(p + 36, (uint16_t)b->pwm_left);
    p[38] = b->mode;
    p[39] = b->flags;
    for (int i = 0; i < 9; i++)
        le_put16(p + 40 + 2 * i, counters[i]);
    send(b, MSG_TELEMETRY, p, TELEMETRY_LEN);
}

void board_control_step(board_t *b, const board_inputs_t *in, uint32_t now_ms)
{
    float metres_per_count = b->metres_per_count;
    int32_t d_right = in->enc_right - b->enc_right, d_left = in->enc_left - b->enc_left;
    board_poll(b, now_ms);
    odometry_update(&b->pose, d_right, d_left, metres_per_count, b->inv_track);
    b->enc_right = in->enc_right;
    b->enc_left = in->enc_left;
    for (int i = 0; i < IR_COUNT; i++)
        b->ir_mm[i] = ir_distance_mm(in->ir_mv[i]);
    if (b->mode == MODE_ONBOARD) {
        float duty[2], moved = 0.5f * metres_per_count * (float)(d_right + d_left);
        nav_step(&b->nav, b->params, &b->pose, b->ir_mm, b->goal_x, b->goal_y, moved, duty);
        b->pwm_right = to_pwm(b, duty[0]);
        b->pwm_left = to_pwm(b, duty[1]);
    }
    send_telemetry(b);
}

size_t board_tx_take(board_t *b, uint8_t *dst, size_t max)
{
    size_t n = b->tx_len < max ? b->tx_len : max;
    for (size_t i = 0; i < n; i++)
        dst[i] = b->tx[(b->tx_head + i) % BOARD_TX_SIZE];
    b->tx_head = (uint16_t)((b->tx_head + n) % BOARD_TX_SIZE);
    b->tx_len = (uint16_t)(b->tx_len - n);
    return n;
}
