% Black box (a) of the OD study, the paper's: only the first two burns' parameters are re-targeted
% from the planning epoch -- the pre-flyby burn's duration and direction, the long burn's start and
% end and one offset of its direction profile (7 controls; the node states are the multiple
% shooting's internals) -- the rest of the design is held (planner.inc, ReplanSet = 1).
ReplanSet = 1;
#Include 'planner.inc'
