/* Message types, payload sizes and codes of protocol version 2 (../PROTOCOL.md). */
#ifndef FAPF_MESSAGES_H
#define FAPF_MESSAGES_H

#define PROTOCOL_VERSION 2

/* Host to board. */
#define MSG_HELLO 0x01         /* (empty) opens a connection (new nonce), clears WATCHDOG */
#define MSG_HEARTBEAT 0x02     /* (empty) keeps the watchdog fed */
#define MSG_WHEEL_COMMAND 0x03 /* f32 right, f32 left: signed PWM duty in [-1, 1] */
#define MSG_SET_GOAL 0x04      /* f32 x, f32 y (m) */
#define MSG_SET_PARAM 0x05     /* u8 index, f32 value */
#define MSG_START 0x06         /* u8 mode (MODE_HOST or MODE_ONBOARD) */
#define MSG_STOP 0x07          /* (empty) */
#define MSG_ESTOP 0x08         /* (empty) latched until a CLEAR_ESTOP after a later HELLO */
#define MSG_SET_POSE 0x09      /* f32 x, f32 y, f32 theta: reset odometry */
#define MSG_CLEAR_ESTOP 0x0A   /* u16 nonce of this connection: release the ESTOP latch */

/* Board to host. */
/* HELLO_REPLY: u8 version, u8 param count, u16 control period ms, u8 max payload, u16 nonce,
   u16 seq of the HELLO answered, u8 flags */
#define MSG_HELLO_REPLY 0x81
#define MSG_TELEMETRY 0x82   /* see TELEMETRY_LEN and PROTOCOL.md */
#define MSG_ACK 0x83         /* u16 seq, u8 type of the accepted frame */
#define MSG_NACK 0x84        /* u16 seq, u8 type, u8 code, u8 detail */

#define HELLO_REPLY_LEN 10
#define TELEMETRY_LEN 58
#define ACK_LEN 3
#define NACK_LEN 5

/* NACK codes. */
#define NACK_VERSION 1      /* header version differs; detail = the board's version */
#define NACK_UNKNOWN_TYPE 2 /* detail = 0 */
#define NACK_BAD_LENGTH 3   /* payload length wrong for the type; detail = expected length */
#define NACK_BAD_VALUE 4    /* parameter index or value, or mode, out of range */
#define NACK_STATE 5        /* not allowed now (no connection, START while ESTOP latched, ...) */
#define NACK_UNSUPPORTED 6  /* known but not built into this firmware */
#define NACK_SEQUENCE 7     /* seq not above the last one accepted: a replayed or reordered frame */

/* Modes. */
#define MODE_IDLE 0
#define MODE_HOST 1    /* host sends wheel commands; the board senses and actuates */
#define MODE_ONBOARD 2 /* the board runs the planner and controllers itself */

/* Status flags in telemetry. */
#define FLAG_ESTOP 0x01    /* emergency stop latched */
#define FLAG_WATCHDOG 0x02 /* the watchdog stopped the motors since the last START */
#define FLAG_GOAL_SET 0x04

#endif
