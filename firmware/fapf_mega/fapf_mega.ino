// FAPF robot firmware for the Arduino Mega 2560: the thin hardware layer.
// Everything that can be tested on a PC is in ../fapf (board.c); this file reads the encoders and
// the IR sensors, drives the L298N, and moves bytes between UART0 and the board logic without ever
// waiting for the link. Pin map: ../README.md.

#include <board.h>

// Encoders: each rising edge of channel A (an external interrupt) is one count, 1000 per 3 wheel
// revolutions; channel B, read in the ISR, gives the direction. Plain inputs: the encoder boards
// drive the lines (add external pull-ups for open-collector encoders).
const uint8_t ENC_LEFT_A = 2, ENC_RIGHT_A = 3, ENC_LEFT_B = 30, ENC_RIGHT_B = 31;
// L298N: ENA/ENB take the PWM, IN1..IN4 the direction.
const uint8_t EN_RIGHT = 5, EN_LEFT = 6;
const uint8_t IN1_RIGHT = 24, IN2_RIGHT = 25, IN3_LEFT = 26, IN4_LEFT = 27;
// High while a control step runs: lets the emulator and a logic analyser time it.
const uint8_t STEP_PIN = 13;
// IR sensors on ADC0..ADC4 (A0..A4), sampled by interrupt once per control period: each completed
// conversion stores its result and starts the next channel's, until all five are done (5 x 13 ADC
// clocks at 16 MHz / 128: 0.52 ms). The round starts ADC_LEAD_MS before each control step, so the
// step reads samples about 2 ms old without waiting (five blocking analogRead calls took about
// 8,300 cycles) and without ADC interrupts (free-running, they cost it 2,000 cycles).
const uint8_t ADC_LEAD_MS = 2;
static volatile uint16_t adc_raw[IR_COUNT];
static volatile uint8_t adc_channel;
static uint8_t adc_round_started;

static board_t board;
static volatile int32_t count_left, count_right;
static uint32_t next_step_ms;

// Forward (the wheel rolls the robot forward) when B is low at the rising edge of A.
static void on_left_pulse() { count_left += digitalRead(ENC_LEFT_B) ? -1 : 1; }
static void on_right_pulse() { count_right += digitalRead(ENC_RIGHT_B) ? -1 : 1; }

static void drive(uint8_t en, uint8_t in_a, uint8_t in_b, int16_t pwm)
{
    digitalWrite(in_a, pwm > 0 ? HIGH : LOW);
    digitalWrite(in_b, pwm < 0 ? HIGH : LOW);
    analogWrite(en, pwm < 0 ? -pwm : pwm);
}

ISR(ADC_vect)
{
    uint8_t ch = adc_channel;
    adc_raw[ch] = ADC;
    if (++ch == IR_COUNT)
        return;  // the round is complete
    adc_channel = ch;
    ADMUX = _BV(REFS0) | ch;  // AVcc reference, single-ended ADC0..ADC4 (MUX5 = 0)
    ADCSRA |= _BV(ADSC);
}

static void setup_adc()
{
    ADCSRB = 0;
    ADCSRA = _BV(ADEN) | _BV(ADIE) | _BV(ADPS2) | _BV(ADPS1) | _BV(ADPS0);
}

static void start_adc_round()
{
    adc_channel = 0;
    ADMUX = _BV(REFS0);
    ADCSRA |= _BV(ADSC);
}

// floor(raw x 5000 / 1023) without a 32-bit division: x / 1024 underestimates by less than 5.
static uint16_t adc_to_mv(uint16_t raw)
{
    uint32_t x = (uint32_t)raw * 5000UL;
    uint32_t q = (uint16_t)(x >> 8) >> 2, r = x - q * 1023UL;  // x >> 10 without a 10-step loop
    while (r >= 1023UL) {
        q++;
        r -= 1023UL;
    }
    return (uint16_t)q;
}

static void read_inputs(board_inputs_t *in)
{
    uint16_t raw[IR_COUNT];
    noInterrupts();  // 32-bit counters, 16-bit samples: read each in one piece
    in->enc_left = count_left;
    in->enc_right = count_right;
    for (uint8_t i = 0; i < IR_COUNT; i++)
        raw[i] = adc_raw[i];
    interrupts();
    for (uint8_t i = 0; i < IR_COUNT; i++)
        in->ir_mv[i] = adc_to_mv(raw[i]);
}

// Hands queued bytes to the serial driver only as far as its buffer has room.
static void send_pending()
{
    uint8_t chunk[64];
    int room = Serial.availableForWrite();
    size_t n = board_tx_take(&board, chunk, room > 0 ? (size_t)room : 0);
    if (n)
        Serial.write(chunk, n);
}

void setup()
{
    pinMode(ENC_LEFT_A, INPUT);
    pinMode(ENC_RIGHT_A, INPUT);
    pinMode(ENC_LEFT_B, INPUT);
    pinMode(ENC_RIGHT_B, INPUT);
    const uint8_t outputs[] = {EN_RIGHT, EN_LEFT, IN1_RIGHT, IN2_RIGHT, IN3_LEFT, IN4_LEFT, STEP_PIN};
    for (uint8_t pin : outputs) {
        pinMode(pin, OUTPUT);
        digitalWrite(pin, LOW);
    }
    attachInterrupt(digitalPinToInterrupt(ENC_LEFT_A), on_left_pulse, RISING);
    attachInterrupt(digitalPinToInterrupt(ENC_RIGHT_A), on_right_pulse, RISING);
    Serial.begin(115200);
    setup_adc();
    start_adc_round();
    board_init(&board, millis());
    // ticks at whole periods since power-on, whatever setup took
    next_step_ms = (millis() / BOARD_PERIOD_MS + 1) * BOARD_PERIOD_MS;
}

void loop()
{
    uint32_t now = millis();
    if (Serial.available() > 0)  // when bytes arrive, in us: the host's and its USB link's jitter
        board_stir(&board, (uint16_t)micros());
    while (Serial.available() > 0)  // at most the 64 bytes the driver has buffered
        board_receive(&board, (uint8_t)Serial.read(), now);
    now = millis();  // a START(ONBOARD) may have spent 0.33 s building the FLC tables
    board_poll(&board, now);
    if (!adc_round_started && (int32_t)(now - (next_step_ms - ADC_LEAD_MS)) >= 0) {
        start_adc_round();  // late after a busy pass: the step reads the last round's samples
        adc_round_started = 1;
    }
    if ((int32_t)(now - next_step_ms) >= 0) {
        do  // ticks missed while busy are skipped, not caught up in a burst
            next_step_ms += BOARD_PERIOD_MS;
        while ((int32_t)(now - next_step_ms) >= 0);
        digitalWrite(STEP_PIN, HIGH);
        board_inputs_t in;
        read_inputs(&in);
        board_control_step(&board, &in, now);
        digitalWrite(STEP_PIN, LOW);
        adc_round_started = 0;
        uint16_t mv = in.ir_mv[0] + in.ir_mv[1] + in.ir_mv[2] + in.ir_mv[3] + in.ir_mv[4];
        board_stir(&board, mv);  // the sensors' noise
    }
    drive(EN_RIGHT, IN1_RIGHT, IN2_RIGHT, board.pwm_right);
    drive(EN_LEFT, IN3_LEFT, IN4_LEFT, board.pwm_left);
    send_pending();
}
