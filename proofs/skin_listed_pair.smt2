; Lemma: skin_listed_pair -- the converse bound: a pair that CellSearch::find lists has
;   d2 < reach^2 with reach = (R_a + margin) + R_b >= 0, hence its distance
;   d = sqrt(d2) < R_a + R_b + margin: no listed pair was farther than R_i + R_j + s at
;   build time (margin = skin s in Verlet mode, 0 in reference mode).
; Justifies: CellSearch::find in src/neighbour.rs (`if d2 < reach * reach`).
; Assumes: real arithmetic for d2 and reach (their rounding is not modelled);
;   R_a, R_b, margin >= 0.
; Kind: real arithmetic (QF_NRA), scalar.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const d2 Real)
(declare-const d Real)
(declare-const ra Real)
(declare-const rb Real)
(declare-const margin Real)
(assert (>= ra 0.0))
(assert (>= rb 0.0))
(assert (>= margin 0.0))
(define-fun reach () Real (+ (+ ra margin) rb))
(assert (>= d 0.0))
(assert (= (* d d) d2))
(assert (< d2 (* reach reach)))
(assert (not (< d reach)))
(check-sat)
