<?xml version="1.0" encoding="UTF-8"?>
<!-- Two-lane highway (west to east) with a one-lane on-ramp joining through a 250 m acceleration lane. -->
<nodes>
    <node id="hw_start" x="-500.0" y="0.0" type="priority"/>
    <node id="ramp_start" x="-300.0" y="-45.0" type="priority"/>
    <node id="merge" x="0.0" y="0.0" type="priority"/>
    <node id="lane_drop" x="250.0" y="0.0" type="zipper"/>
    <node id="hw_end" x="900.0" y="0.0" type="priority"/>
</nodes>
