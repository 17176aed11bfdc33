% Black box (a') of the OD study: the paper's re-plan made square -- 6 controls for the 6 goals of
% the fixed DRO arrival: the pre-flyby burn's duration and direction, the long burn's end and one
% offset of its direction profile; the long burn's start held with the rest of the design
% (planner.inc, ReplanSet = 2). With as many controls as goals the re-plan is unique, whatever the
% solver's path (docs/od_study.md).
ReplanSet = 2;
#Include 'planner.inc'
