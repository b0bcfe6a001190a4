<?xml version="1.0" encoding="UTF-8"?>
<!-- Lanes tagged simbench.type=ramp become LaneType.RAMP in the LaneMap. -->
<edges>
    <edge id="hw_in" from="hw_start" to="merge" numLanes="2" speed="30.0" priority="3"/>
    <edge id="ramp" from="ramp_start" to="merge" numLanes="1" speed="22.0" priority="1" spreadType="center"
          shape="-300.00,-45.00 -150.00,-45.00 -139.62,-44.38 -129.23,-42.64 -118.85,-40.00 -108.46,-36.65 -98.08,-32.79 -87.69,-28.63 -77.31,-24.37 -66.92,-20.21 -56.54,-16.35 -46.15,-13.00 -35.77,-10.36 -25.38,-8.62 -15.00,-8.00">
        <lane index="0"><param key="simbench.type" value="ramp"/></lane>
    </edge>
    <edge id="hw_acc" from="merge" to="lane_drop" numLanes="3" speed="30.0" priority="3">
        <lane index="0" speed="25.0"><param key="simbench.type" value="ramp"/></lane>
    </edge>
    <edge id="hw_out" from="lane_drop" to="hw_end" numLanes="2" speed="30.0" priority="3"/>
</edges>
