; The "adl" domain of the bedside assistance system (Kapusta 2018, section 3.3.4 and
; Fig. 3.6), as summarised in original_system.md section 8: hrl_task_planning's
; params/adl.domain on gt-ros-pkg/hrl-assistive, branch
; integrated_system_evaluation, which the original solved with FF.
;
; The 11 actions, their preconditions and effects, follow the section 8 table; the
; parameters follow adl_states.py (model only for the tag, occupancy, head and
; move-back steps; task and model for the rest; none for stop_tracking).
; Negative preconditions are kept as in the original: this is why the domain
; needs a planner that reads them (Fast Downward through Unified Planning).
;
; Differences from the original file, none of which changes a plan:
; * :requirements also names :negative-preconditions and
;   :universal-preconditions, which the original used without declaring;
; * the task constants hold the original's eight (wiping_mouth, scratching,
;   blanket, forehead, feeding, bathing, dressing, shaving) and the names of
;   taskcentric's built-in tasks its task menu maps to (see
;   taskcentric.bedside.planning.MENU_TASKS);
; * move_arm also needs (base-reached ?t ?m). The original's plan from its fixed
;   init always moved the base first, but a replan after a failed drive would reach
;   the arm out toward the person from the wrong place (found in simulation).

(define (domain adl)
 (:requirements :typing :negative-preconditions :universal-preconditions
                :conditional-effects)
 (:types
  dof tag - physobj
  task model - params)

 (:constants
  bed spine - dof
  bed_tag - tag
  autobed wheelchair - model
  wiping_mouth scratching blanket forehead feeding bathing dressing shaving - task
  scratching_knee_left adjusting_blanket wiping_forehead bathing_legs arm_hygiene - task)

 (:predicates
  (configured ?d - dof ?t - task ?m - model)
  (head-registered ?m - model)
  (occupied ?m - model)
  (found-tag ?m - model)
  (is-tracking-tag ?m - model)
  (base-selected ?t - task ?m - model)
  (base-reached ?t - task ?m - model)
  (arm-reached ?t - task ?m - model)
  (task-completed ?t - task ?m - model)
  (arm-home ?t - task ?m - model)
  (too-close ?m - model))

 (:action find_tag
  :parameters (?m - model)
  :precondition (not (found-tag ?m))
  :effect (found-tag ?m))

 (:action check_occupancy
  :parameters (?m - model)
  :effect (occupied ?m))

 (:action register_head
  :parameters (?m - model)
  :precondition (and (found-tag ?m) (not (head-registered ?m)))
  :effect (head-registered ?m))

 (:action track_tag
  :parameters (?m - model)
  :precondition (found-tag ?m)
  :effect (is-tracking-tag ?m))

 (:action move_back
  :parameters (?m - model)
  :precondition (too-close ?m)
  :effect (not (too-close ?m)))

 (:action call_base_selection
  :parameters (?t - task ?m - model)
  :precondition (and (head-registered ?m) (occupied ?m) (is-tracking-tag ?m)
                     (not (too-close ?m)))
  :effect (base-selected ?t ?m))

 (:action configure_model_robot
  :parameters (?t - task ?m - model)
  :precondition (and (found-tag ?m) (base-selected ?t ?m) (not (too-close ?m)))
  :effect (and (forall (?d - dof) (configured ?d ?t ?m)) (arm-home ?t ?m)))

 (:action move_robot
  :parameters (?t - task ?m - model)
  :precondition (and (base-selected ?t ?m) (forall (?d - dof) (configured ?d ?t ?m))
                     (not (too-close ?m)) (is-tracking-tag ?m))
  :effect (base-reached ?t ?m))

 (:action stop_tracking
  :parameters ()
  :effect (forall (?m - model) (not (is-tracking-tag ?m))))

 (:action move_arm
  :parameters (?t - task ?m - model)
  :precondition (and (not (is-tracking-tag ?m)) (base-selected ?t ?m) (arm-home ?t ?m)
                     (base-reached ?t ?m))
  :effect (arm-reached ?t ?m))

 (:action do_task
  :parameters (?t - task ?m - model)
  :precondition (and (base-selected ?t ?m) (base-reached ?t ?m) (arm-reached ?t ?m))
  :effect (task-completed ?t ?m)))
