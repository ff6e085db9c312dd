<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-14T04:58:11.152089+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="/work/main/sumo_nets/road_700000m_rb630000m.nod.xml"/>
        <edge-files value="/work/main/sumo_nets/road_700000m_rb630000m.edg.xml"/>
    </input>

    <output>
        <output-file value="/work/main/sumo_nets/.road_700000m_rb630000m.net.xml.3paifdzn.net.xml"/>
    </output>

    <processing>
        <geometry.remove value="false"/>
        <offset.disable-normalization value="true"/>
    </processing>

    <junctions>
        <no-internal-links value="true"/>
        <no-turnarounds value="true"/>
    </junctions>

    <report>
        <no-warnings value="true"/>
    </report>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,700010.00,0.00" origBoundary="0.00,0.00,700010.00,0.00" projParameter="!"/>

    <edge id="downstream" from="p2" to="p3" priority="-1" length="69710.00">
        <lane id="downstream_0" index="0" speed="100.00" length="69710.00" shape="630300.00,-1.60 700010.00,-1.60"/>
    </edge>
    <edge id="rubberneck" from="p1" to="p2" priority="-1" length="300.00">
        <lane id="rubberneck_0" index="0" speed="100.00" length="300.00" shape="630000.00,-1.60 630300.00,-1.60"/>
    </edge>
    <edge id="upstream" from="p0" to="p1" priority="-1" length="630000.00">
        <lane id="upstream_0" index="0" speed="100.00" length="630000.00" shape="0.00,-1.60 630000.00,-1.60"/>
    </edge>

    <junction id="p0" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-3.20"/>
    <junction id="p1" type="priority" x="630000.00" y="0.00" incLanes="upstream_0" intLanes="" shape="630000.00,0.00 630000.00,-3.20 630000.00,0.00">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="p2" type="priority" x="630300.00" y="0.00" incLanes="rubberneck_0" intLanes="" shape="630300.00,0.00 630300.00,-3.20 630300.00,0.00">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="p3" type="dead_end" x="700010.00" y="0.00" incLanes="downstream_0" intLanes="" shape="700010.00,-3.20 700010.00,0.00"/>

    <connection from="rubberneck" to="downstream" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="upstream" to="rubberneck" fromLane="0" toLane="0" dir="s" state="M"/>

</net>
