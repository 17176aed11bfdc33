% Initial guesses of the transfer planner (transfer.mission), written by
% tools/lunar_design/write_design.py from results/refine4_a.json: the Python mirror of the planner
% (4-segment SE-L1 burn, tools/lunar_design/refine4.py)
% (tools/lunar_design/planner.py) left a match gap of 18857.906 km, 5.3749 m/s.
% Days count from the deployment epoch; angles in radians (VNB axes about the Earth).
Create Variable PreDur PreAz PreEl TS LDur LAz1 LEl1 LAz2 LEl2 LAz3 LEl3 LAz4 LEl4 ArrShift;
Create Variable PreDur0 PreAz0 PreEl0 TS0 LDur0 LAz10 LEl10 LAz20 LEl20 LAz30 LEl30 LAz40 LEl40 ArrShift0;
PreDur0 = 2.41904407315188;
PreAz0 = -1.5464137627666;
PreEl0 = -0.00349321745532045;
TS0 = 48.11174014904;
LDur0 = 40.2034510834308;
LAz10 = 0.253490112257964;
LEl10 = 0.225208836456481;
LAz20 = -0.831476305230014;
LEl20 = 0.270923144271739;
LAz30 = 0.542902497740599;
LEl30 = -0.288783270141268;
LAz40 = -0.0935506460935723;
LEl40 = -0.247106717102173;
ArrShift0 = 9.02784772851694;
Create Variable TM;
TM = 103;          % match epoch, days from deployment (fixed)
