; Lemma: horizon_stored -- the list stores horizons and frame speeds as f32 rounded the safe
;   way: a horizon h (f64) as stored_horizon(h) <= h, a frame speed w as stored_speed(w) >= w.
;   Both take s = (f32) h, the conversion rounding to nearest (RNE), and where it went the
;   wrong way (f64(s) > h, resp. f64(s) < w) step s by one unit in its bit pattern b:
;     stored_horizon: b - 1 if the sign bit of b is clear, else b + 1;
;     stored_speed:   b + 1 if the sign bit of b is clear, else b - 1.
;   Claim, for every f64 h that is not NaN: the result is not NaN and f64(result) <= h
;   (resp. >= w); and a horizon of -inf (ALWAYS) is stored as -inf. With these, the wake
;   test reach(u_i, u_j, W', t) >= H' with the stored W' >= W and H' <= H wakes every
;   candidate the f64 values would (W' is a frame speed >= |f_i - f_j| as W is, and write_back
;   takes the reach with the same W', so horizon_rounding holds with W' in place of W; a
;   reach below H' is below H): the stored values leave out no contact.
; Justifies: granula_kernels::horizon::{stored_horizon, stored_speed}; the f32 columns
;   `horizons` and `frame_speeds` of the world's list.
; Assumes: the IEEE 754 binary32/binary64 formats and Rust's `as f32` rounding to nearest
;   (ties to even); `f32::from_bits` of a bit pattern is the IEEE value it encodes.
; Kind: bit-precise floating point and bit vectors (QF_FPBV), exact IEEE semantics.
; Code: horizon_storage b5500b60575fe123
; Code: write_back_horizon 563dd0b407f566dc
; Code: set_frame_speeds eb93183097a39c7c
; Expect: unsat (proved)
(set-logic QF_FPBV)
(declare-const h (_ FloatingPoint 11 53))
(declare-const b (_ BitVec 32))
(define-fun s () (_ FloatingPoint 8 24) ((_ to_fp 8 24) RNE h))
(assert (not (fp.isNaN h)))
(assert (= ((_ to_fp 8 24) b) s))
(define-fun positive () Bool (= ((_ extract 31 31) b) #b0))
(define-fun below () (_ BitVec 32) (ite positive (bvsub b #x00000001) (bvadd b #x00000001)))
(define-fun stored () (_ FloatingPoint 8 24)
  ((_ to_fp 8 24) (ite (fp.gt ((_ to_fp 11 53) RNE s) h) below b)))
(assert (or (fp.isNaN stored)
            (not (fp.leq ((_ to_fp 11 53) RNE stored) h))
            (and (fp.isInfinite h) (fp.isNegative h) (not (and (fp.isInfinite stored) (fp.isNegative stored))))))
(check-sat)
(reset)
(set-logic QF_FPBV)
(declare-const w (_ FloatingPoint 11 53))
(declare-const b (_ BitVec 32))
(define-fun s () (_ FloatingPoint 8 24) ((_ to_fp 8 24) RNE w))
(assert (not (fp.isNaN w)))
(assert (= ((_ to_fp 8 24) b) s))
(define-fun positive () Bool (= ((_ extract 31 31) b) #b0))
(define-fun above () (_ BitVec 32) (ite positive (bvadd b #x00000001) (bvsub b #x00000001)))
(define-fun stored () (_ FloatingPoint 8 24)
  ((_ to_fp 8 24) (ite (fp.lt ((_ to_fp 11 53) RNE s) w) above b)))
(assert (or (fp.isNaN stored) (not (fp.geq ((_ to_fp 11 53) RNE stored) w))))
(check-sat)
