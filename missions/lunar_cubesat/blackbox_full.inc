% Black box (b) of the OD study: the full re-plan -- the multiple-shooting planner (planner.inc)
% re-solves every burn parameter (pre-flyby duration and direction, long-burn start, end and 27
% segment directions, the approach burn) and the node states by the minimum-norm Newton step.
ReplanSet = 0;
#Include 'planner.inc'
