<?xml version="1.0" encoding="UTF-8"?>
<!-- The main road (east-west, one lane each way, priority 3) has right of way over the side road (north-south,
     two lanes per approach, priority 1: the right lane turns right or goes straight, the left one goes straight or turns left). -->
<edges>
    <edge id="n_in" from="north" to="center" numLanes="2" speed="13.89" priority="1"/>
    <edge id="n_out" from="center" to="north" numLanes="2" speed="13.89" priority="1"/>
    <edge id="s_in" from="south" to="center" numLanes="2" speed="13.89" priority="1"/>
    <edge id="s_out" from="center" to="south" numLanes="2" speed="13.89" priority="1"/>
    <edge id="e_in" from="east" to="center" numLanes="1" speed="13.89" priority="3"/>
    <edge id="e_out" from="center" to="east" numLanes="1" speed="13.89" priority="3"/>
    <edge id="w_in" from="west" to="center" numLanes="1" speed="13.89" priority="3"/>
    <edge id="w_out" from="center" to="west" numLanes="1" speed="13.89" priority="3"/>
</edges>
