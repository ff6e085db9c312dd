<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-14T04:58:10.902810+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="/work/main/sumo_nets/ring_5000m.nod.xml"/>
        <edge-files value="/work/main/sumo_nets/ring_5000m.edg.xml"/>
    </input>

    <output>
        <output-file value="/work/main/sumo_nets/.ring_5000m.net.xml.9hm79tnx.net.xml"/>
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

    <location netOffset="0.00,0.00" convBoundary="-795.77,-795.77,795.77,795.77" origBoundary="-795.77,-795.77,795.77,795.77" projParameter="!"/>

    <edge id="r0" from="n0" to="n1" priority="-1" length="50.00">
        <lane id="r0_0" index="0" speed="100.00" length="50.00" shape="797.37,0.05 795.80,50.02"/>
    </edge>
    <edge id="r1" from="n1" to="n2" priority="-1" length="50.00">
        <lane id="r1_0" index="0" speed="100.00" length="50.00" shape="795.79,50.12 791.09,99.89"/>
    </edge>
    <edge id="r10" from="n10" to="n11" priority="-1" length="50.00">
        <lane id="r10_0" index="0" speed="100.00" length="50.00" shape="645.06,468.72 614.41,508.23"/>
    </edge>
    <edge id="r11" from="n11" to="n12" priority="-1" length="50.00">
        <lane id="r11_0" index="0" speed="100.00" length="50.00" shape="614.35,508.31 581.29,545.81"/>
    </edge>
    <edge id="r12" from="n12" to="n13" priority="-1" length="50.00">
        <lane id="r12_0" index="0" speed="100.00" length="50.00" shape="581.22,545.88 545.88,581.22"/>
    </edge>
    <edge id="r13" from="n13" to="n14" priority="-1" length="50.00">
        <lane id="r13_0" index="0" speed="100.00" length="50.00" shape="545.81,581.29 508.31,614.35"/>
    </edge>
    <edge id="r14" from="n14" to="n15" priority="-1" length="50.00">
        <lane id="r14_0" index="0" speed="100.00" length="50.00" shape="508.23,614.41 468.72,645.06"/>
    </edge>
    <edge id="r15" from="n15" to="n16" priority="-1" length="50.00">
        <lane id="r15_0" index="0" speed="100.00" length="50.00" shape="468.64,645.12 427.30,673.21"/>
    </edge>
    <edge id="r16" from="n16" to="n17" priority="-1" length="50.00">
        <lane id="r16_0" index="0" speed="100.00" length="50.00" shape="427.21,673.27 384.18,698.72"/>
    </edge>
    <edge id="r17" from="n17" to="n18" priority="-1" length="50.00">
        <lane id="r17_0" index="0" speed="100.00" length="50.00" shape="384.10,698.77 339.55,721.47"/>
    </edge>
    <edge id="r18" from="n18" to="n19" priority="-1" length="50.00">
        <lane id="r18_0" index="0" speed="100.00" length="50.00" shape="339.46,721.51 293.58,741.36"/>
    </edge>
    <edge id="r19" from="n19" to="n20" priority="-1" length="50.00">
        <lane id="r19_0" index="0" speed="100.00" length="50.00" shape="293.48,741.40 246.45,758.34"/>
    </edge>
    <edge id="r2" from="n2" to="n3" priority="-1" length="50.00">
        <lane id="r2_0" index="0" speed="100.00" length="50.00" shape="791.08,99.99 783.26,149.36"/>
    </edge>
    <edge id="r20" from="n20" to="n21" priority="-1" length="50.00">
        <lane id="r20_0" index="0" speed="100.00" length="50.00" shape="246.36,758.37 198.35,772.31"/>
    </edge>
    <edge id="r21" from="n21" to="n22" priority="-1" length="50.00">
        <lane id="r21_0" index="0" speed="100.00" length="50.00" shape="198.25,772.33 149.46,783.24"/>
    </edge>
    <edge id="r22" from="n22" to="n23" priority="-1" length="50.00">
        <lane id="r22_0" index="0" speed="100.00" length="50.00" shape="149.36,783.26 99.99,791.08"/>
    </edge>
    <edge id="r23" from="n23" to="n24" priority="-1" length="50.00">
        <lane id="r23_0" index="0" speed="100.00" length="50.00" shape="99.89,791.09 50.12,795.79"/>
    </edge>
    <edge id="r24" from="n24" to="n25" priority="-1" length="50.00">
        <lane id="r24_0" index="0" speed="100.00" length="50.00" shape="50.02,795.80 0.05,797.37"/>
    </edge>
    <edge id="r25" from="n25" to="n26" priority="-1" length="50.00">
        <lane id="r25_0" index="0" speed="100.00" length="50.00" shape="-0.05,797.37 -50.02,795.80"/>
    </edge>
    <edge id="r26" from="n26" to="n27" priority="-1" length="50.00">
        <lane id="r26_0" index="0" speed="100.00" length="50.00" shape="-50.12,795.79 -99.89,791.09"/>
    </edge>
    <edge id="r27" from="n27" to="n28" priority="-1" length="50.00">
        <lane id="r27_0" index="0" speed="100.00" length="50.00" shape="-99.99,791.08 -149.36,783.26"/>
    </edge>
    <edge id="r28" from="n28" to="n29" priority="-1" length="50.00">
        <lane id="r28_0" index="0" speed="100.00" length="50.00" shape="-149.46,783.24 -198.25,772.33"/>
    </edge>
    <edge id="r29" from="n29" to="n30" priority="-1" length="50.00">
        <lane id="r29_0" index="0" speed="100.00" length="50.00" shape="-198.35,772.31 -246.36,758.37"/>
    </edge>
    <edge id="r3" from="n3" to="n4" priority="-1" length="50.00">
        <lane id="r3_0" index="0" speed="100.00" length="50.00" shape="783.24,149.46 772.33,198.25"/>
    </edge>
    <edge id="r30" from="n30" to="n31" priority="-1" length="50.00">
        <lane id="r30_0" index="0" speed="100.00" length="50.00" shape="-246.45,758.34 -293.48,741.40"/>
    </edge>
    <edge id="r31" from="n31" to="n32" priority="-1" length="50.00">
        <lane id="r31_0" index="0" speed="100.00" length="50.00" shape="-293.58,741.36 -339.46,721.51"/>
    </edge>
    <edge id="r32" from="n32" to="n33" priority="-1" length="50.00">
        <lane id="r32_0" index="0" speed="100.00" length="50.00" shape="-339.55,721.47 -384.10,698.77"/>
    </edge>
    <edge id="r33" from="n33" to="n34" priority="-1" length="50.00">
        <lane id="r33_0" index="0" speed="100.00" length="50.00" shape="-384.18,698.72 -427.21,673.27"/>
    </edge>
    <edge id="r34" from="n34" to="n35" priority="-1" length="50.00">
        <lane id="r34_0" index="0" speed="100.00" length="50.00" shape="-427.30,673.21 -468.64,645.12"/>
    </edge>
    <edge id="r35" from="n35" to="n36" priority="-1" length="50.00">
        <lane id="r35_0" index="0" speed="100.00" length="50.00" shape="-468.72,645.06 -508.23,614.41"/>
    </edge>
    <edge id="r36" from="n36" to="n37" priority="-1" length="50.00">
        <lane id="r36_0" index="0" speed="100.00" length="50.00" shape="-508.31,614.35 -545.81,581.29"/>
    </edge>
    <edge id="r37" from="n37" to="n38" priority="-1" length="50.00">
        <lane id="r37_0" index="0" speed="100.00" length="50.00" shape="-545.88,581.22 -581.22,545.88"/>
    </edge>
    <edge id="r38" from="n38" to="n39" priority="-1" length="50.00">
        <lane id="r38_0" index="0" speed="100.00" length="50.00" shape="-581.29,545.81 -614.35,508.31"/>
    </edge>
    <edge id="r39" from="n39" to="n40" priority="-1" length="50.00">
        <lane id="r39_0" index="0" speed="100.00" length="50.00" shape="-614.41,508.23 -645.06,468.72"/>
    </edge>
    <edge id="r4" from="n4" to="n5" priority="-1" length="50.00">
        <lane id="r4_0" index="0" speed="100.00" length="50.00" shape="772.31,198.35 758.37,246.36"/>
    </edge>
    <edge id="r40" from="n40" to="n41" priority="-1" length="50.00">
        <lane id="r40_0" index="0" speed="100.00" length="50.00" shape="-645.12,468.64 -673.21,427.30"/>
    </edge>
    <edge id="r41" from="n41" to="n42" priority="-1" length="50.00">
        <lane id="r41_0" index="0" speed="100.00" length="50.00" shape="-673.27,427.21 -698.72,384.18"/>
    </edge>
    <edge id="r42" from="n42" to="n43" priority="-1" length="50.00">
        <lane id="r42_0" index="0" speed="100.00" length="50.00" shape="-698.77,384.10 -721.47,339.55"/>
    </edge>
    <edge id="r43" from="n43" to="n44" priority="-1" length="50.00">
        <lane id="r43_0" index="0" speed="100.00" length="50.00" shape="-721.51,339.46 -741.36,293.58"/>
    </edge>
    <edge id="r44" from="n44" to="n45" priority="-1" length="50.00">
        <lane id="r44_0" index="0" speed="100.00" length="50.00" shape="-741.40,293.48 -758.34,246.45"/>
    </edge>
    <edge id="r45" from="n45" to="n46" priority="-1" length="50.00">
        <lane id="r45_0" index="0" speed="100.00" length="50.00" shape="-758.37,246.36 -772.31,198.35"/>
    </edge>
    <edge id="r46" from="n46" to="n47" priority="-1" length="50.00">
        <lane id="r46_0" index="0" speed="100.00" length="50.00" shape="-772.33,198.25 -783.24,149.46"/>
    </edge>
    <edge id="r47" from="n47" to="n48" priority="-1" length="50.00">
        <lane id="r47_0" index="0" speed="100.00" length="50.00" shape="-783.26,149.36 -791.08,99.99"/>
    </edge>
    <edge id="r48" from="n48" to="n49" priority="-1" length="50.00">
        <lane id="r48_0" index="0" speed="100.00" length="50.00" shape="-791.09,99.89 -795.79,50.12"/>
    </edge>
    <edge id="r49" from="n49" to="n50" priority="-1" length="50.00">
        <lane id="r49_0" index="0" speed="100.00" length="50.00" shape="-795.80,50.02 -797.37,0.05"/>
    </edge>
    <edge id="r5" from="n5" to="n6" priority="-1" length="50.00">
        <lane id="r5_0" index="0" speed="100.00" length="50.00" shape="758.34,246.45 741.40,293.48"/>
    </edge>
    <edge id="r50" from="n50" to="n51" priority="-1" length="50.00">
        <lane id="r50_0" index="0" speed="100.00" length="50.00" shape="-797.37,-0.05 -795.80,-50.02"/>
    </edge>
    <edge id="r51" from="n51" to="n52" priority="-1" length="50.00">
        <lane id="r51_0" index="0" speed="100.00" length="50.00" shape="-795.79,-50.12 -791.09,-99.89"/>
    </edge>
    <edge id="r52" from="n52" to="n53" priority="-1" length="50.00">
        <lane id="r52_0" index="0" speed="100.00" length="50.00" shape="-791.08,-99.99 -783.26,-149.36"/>
    </edge>
    <edge id="r53" from="n53" to="n54" priority="-1" length="50.00">
        <lane id="r53_0" index="0" speed="100.00" length="50.00" shape="-783.24,-149.46 -772.33,-198.25"/>
    </edge>
    <edge id="r54" from="n54" to="n55" priority="-1" length="50.00">
        <lane id="r54_0" index="0" speed="100.00" length="50.00" shape="-772.31,-198.35 -758.37,-246.36"/>
    </edge>
    <edge id="r55" from="n55" to="n56" priority="-1" length="50.00">
        <lane id="r55_0" index="0" speed="100.00" length="50.00" shape="-758.34,-246.45 -741.40,-293.48"/>
    </edge>
    <edge id="r56" from="n56" to="n57" priority="-1" length="50.00">
        <lane id="r56_0" index="0" speed="100.00" length="50.00" shape="-741.36,-293.58 -721.51,-339.46"/>
    </edge>
    <edge id="r57" from="n57" to="n58" priority="-1" length="50.00">
        <lane id="r57_0" index="0" speed="100.00" length="50.00" shape="-721.47,-339.55 -698.77,-384.10"/>
    </edge>
    <edge id="r58" from="n58" to="n59" priority="-1" length="50.00">
        <lane id="r58_0" index="0" speed="100.00" length="50.00" shape="-698.72,-384.18 -673.27,-427.21"/>
    </edge>
    <edge id="r59" from="n59" to="n60" priority="-1" length="50.00">
        <lane id="r59_0" index="0" speed="100.00" length="50.00" shape="-673.21,-427.30 -645.12,-468.64"/>
    </edge>
    <edge id="r6" from="n6" to="n7" priority="-1" length="50.00">
        <lane id="r6_0" index="0" speed="100.00" length="50.00" shape="741.36,293.58 721.51,339.46"/>
    </edge>
    <edge id="r60" from="n60" to="n61" priority="-1" length="50.00">
        <lane id="r60_0" index="0" speed="100.00" length="50.00" shape="-645.06,-468.72 -614.41,-508.23"/>
    </edge>
    <edge id="r61" from="n61" to="n62" priority="-1" length="50.00">
        <lane id="r61_0" index="0" speed="100.00" length="50.00" shape="-614.35,-508.31 -581.29,-545.81"/>
    </edge>
    <edge id="r62" from="n62" to="n63" priority="-1" length="50.00">
        <lane id="r62_0" index="0" speed="100.00" length="50.00" shape="-581.22,-545.88 -545.88,-581.22"/>
    </edge>
    <edge id="r63" from="n63" to="n64" priority="-1" length="50.00">
        <lane id="r63_0" index="0" speed="100.00" length="50.00" shape="-545.81,-581.29 -508.31,-614.35"/>
    </edge>
    <edge id="r64" from="n64" to="n65" priority="-1" length="50.00">
        <lane id="r64_0" index="0" speed="100.00" length="50.00" shape="-508.23,-614.41 -468.72,-645.06"/>
    </edge>
    <edge id="r65" from="n65" to="n66" priority="-1" length="50.00">
        <lane id="r65_0" index="0" speed="100.00" length="50.00" shape="-468.64,-645.12 -427.30,-673.21"/>
    </edge>
    <edge id="r66" from="n66" to="n67" priority="-1" length="50.00">
        <lane id="r66_0" index="0" speed="100.00" length="50.00" shape="-427.21,-673.27 -384.18,-698.72"/>
    </edge>
    <edge id="r67" from="n67" to="n68" priority="-1" length="50.00">
        <lane id="r67_0" index="0" speed="100.00" length="50.00" shape="-384.10,-698.77 -339.55,-721.47"/>
    </edge>
    <edge id="r68" from="n68" to="n69" priority="-1" length="50.00">
        <lane id="r68_0" index="0" speed="100.00" length="50.00" shape="-339.46,-721.51 -293.58,-741.36"/>
    </edge>
    <edge id="r69" from="n69" to="n70" priority="-1" length="50.00">
        <lane id="r69_0" index="0" speed="100.00" length="50.00" shape="-293.48,-741.40 -246.45,-758.34"/>
    </edge>
    <edge id="r7" from="n7" to="n8" priority="-1" length="50.00">
        <lane id="r7_0" index="0" speed="100.00" length="50.00" shape="721.47,339.55 698.77,384.10"/>
    </edge>
    <edge id="r70" from="n70" to="n71" priority="-1" length="50.00">
        <lane id="r70_0" index="0" speed="100.00" length="50.00" shape="-246.36,-758.37 -198.35,-772.31"/>
    </edge>
    <edge id="r71" from="n71" to="n72" priority="-1" length="50.00">
        <lane id="r71_0" index="0" speed="100.00" length="50.00" shape="-198.25,-772.33 -149.46,-783.24"/>
    </edge>
    <edge id="r72" from="n72" to="n73" priority="-1" length="50.00">
        <lane id="r72_0" index="0" speed="100.00" length="50.00" shape="-149.36,-783.26 -99.99,-791.08"/>
    </edge>
    <edge id="r73" from="n73" to="n74" priority="-1" length="50.00">
        <lane id="r73_0" index="0" speed="100.00" length="50.00" shape="-99.89,-791.09 -50.12,-795.79"/>
    </edge>
    <edge id="r74" from="n74" to="n75" priority="-1" length="50.00">
        <lane id="r74_0" index="0" speed="100.00" length="50.00" shape="-50.02,-795.80 -0.05,-797.37"/>
    </edge>
    <edge id="r75" from="n75" to="n76" priority="-1" length="50.00">
        <lane id="r75_0" index="0" speed="100.00" length="50.00" shape="0.05,-797.37 50.02,-795.80"/>
    </edge>
    <edge id="r76" from="n76" to="n77" priority="-1" length="50.00">
        <lane id="r76_0" index="0" speed="100.00" length="50.00" shape="50.12,-795.79 99.89,-791.09"/>
    </edge>
    <edge id="r77" from="n77" to="n78" priority="-1" length="50.00">
        <lane id="r77_0" index="0" speed="100.00" length="50.00" shape="99.99,-791.08 149.36,-783.26"/>
    </edge>
    <edge id="r78" from="n78" to="n79" priority="-1" length="50.00">
        <lane id="r78_0" index="0" speed="100.00" length="50.00" shape="149.46,-783.24 198.25,-772.33"/>
    </edge>
    <edge id="r79" from="n79" to="n80" priority="-1" length="50.00">
        <lane id="r79_0" index="0" speed="100.00" length="50.00" shape="198.35,-772.31 246.36,-758.37"/>
    </edge>
    <edge id="r8" from="n8" to="n9" priority="-1" length="50.00">
        <lane id="r8_0" index="0" speed="100.00" length="50.00" shape="698.72,384.18 673.27,427.21"/>
    </edge>
    <edge id="r80" from="n80" to="n81" priority="-1" length="50.00">
        <lane id="r80_0" index="0" speed="100.00" length="50.00" shape="246.45,-758.34 293.48,-741.40"/>
    </edge>
    <edge id="r81" from="n81" to="n82" priority="-1" length="50.00">
        <lane id="r81_0" index="0" speed="100.00" length="50.00" shape="293.58,-741.36 339.46,-721.51"/>
    </edge>
    <edge id="r82" from="n82" to="n83" priority="-1" length="50.00">
        <lane id="r82_0" index="0" speed="100.00" length="50.00" shape="339.55,-721.47 384.10,-698.77"/>
    </edge>
    <edge id="r83" from="n83" to="n84" priority="-1" length="50.00">
        <lane id="r83_0" index="0" speed="100.00" length="50.00" shape="384.18,-698.72 427.21,-673.27"/>
    </edge>
    <edge id="r84" from="n84" to="n85" priority="-1" length="50.00">
        <lane id="r84_0" index="0" speed="100.00" length="50.00" shape="427.30,-673.21 468.64,-645.12"/>
    </edge>
    <edge id="r85" from="n85" to="n86" priority="-1" length="50.00">
        <lane id="r85_0" index="0" speed="100.00" length="50.00" shape="468.72,-645.06 508.23,-614.41"/>
    </edge>
    <edge id="r86" from="n86" to="n87" priority="-1" length="50.00">
        <lane id="r86_0" index="0" speed="100.00" length="50.00" shape="508.31,-614.35 545.81,-581.29"/>
    </edge>
    <edge id="r87" from="n87" to="n88" priority="-1" length="50.00">
        <lane id="r87_0" index="0" speed="100.00" length="50.00" shape="545.88,-581.22 581.22,-545.88"/>
    </edge>
    <edge id="r88" from="n88" to="n89" priority="-1" length="50.00">
        <lane id="r88_0" index="0" speed="100.00" length="50.00" shape="581.29,-545.81 614.35,-508.31"/>
    </edge>
    <edge id="r89" from="n89" to="n90" priority="-1" length="50.00">
        <lane id="r89_0" index="0" speed="100.00" length="50.00" shape="614.41,-508.23 645.06,-468.72"/>
    </edge>
    <edge id="r9" from="n9" to="n10" priority="-1" length="50.00">
        <lane id="r9_0" index="0" speed="100.00" length="50.00" shape="673.21,427.30 645.12,468.64"/>
    </edge>
    <edge id="r90" from="n90" to="n91" priority="-1" length="50.00">
        <lane id="r90_0" index="0" speed="100.00" length="50.00" shape="645.12,-468.64 673.21,-427.30"/>
    </edge>
    <edge id="r91" from="n91" to="n92" priority="-1" length="50.00">
        <lane id="r91_0" index="0" speed="100.00" length="50.00" shape="673.27,-427.21 698.72,-384.18"/>
    </edge>
    <edge id="r92" from="n92" to="n93" priority="-1" length="50.00">
        <lane id="r92_0" index="0" speed="100.00" length="50.00" shape="698.77,-384.10 721.47,-339.55"/>
    </edge>
    <edge id="r93" from="n93" to="n94" priority="-1" length="50.00">
        <lane id="r93_0" index="0" speed="100.00" length="50.00" shape="721.51,-339.46 741.36,-293.58"/>
    </edge>
    <edge id="r94" from="n94" to="n95" priority="-1" length="50.00">
        <lane id="r94_0" index="0" speed="100.00" length="50.00" shape="741.40,-293.48 758.34,-246.45"/>
    </edge>
    <edge id="r95" from="n95" to="n96" priority="-1" length="50.00">
        <lane id="r95_0" index="0" speed="100.00" length="50.00" shape="758.37,-246.36 772.31,-198.35"/>
    </edge>
    <edge id="r96" from="n96" to="n97" priority="-1" length="50.00">
        <lane id="r96_0" index="0" speed="100.00" length="50.00" shape="772.33,-198.25 783.24,-149.46"/>
    </edge>
    <edge id="r97" from="n97" to="n98" priority="-1" length="50.00">
        <lane id="r97_0" index="0" speed="100.00" length="50.00" shape="783.26,-149.36 791.08,-99.99"/>
    </edge>
    <edge id="r98" from="n98" to="n99" priority="-1" length="50.00">
        <lane id="r98_0" index="0" speed="100.00" length="50.00" shape="791.09,-99.89 795.79,-50.12"/>
    </edge>
    <edge id="r99" from="n99" to="n0" priority="-1" length="50.00">
        <lane id="r99_0" index="0" speed="100.00" length="50.00" shape="795.80,-50.02 797.37,-0.05"/>
    </edge>

    <junction id="n0" type="priority" x="795.77" y="0.00" incLanes="r99_0" intLanes="" shape="798.97,-0.10 795.77,0.00 798.97,0.10">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n1" type="priority" x="794.20" y="49.97" incLanes="r0_0" intLanes="" shape="797.40,50.07 794.20,49.97 797.39,50.27">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n10" type="priority" x="643.80" y="467.74" incLanes="r9_0" intLanes="" shape="646.45,469.54 643.80,467.74 646.33,469.70">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n11" type="priority" x="613.15" y="507.25" incLanes="r10_0" intLanes="" shape="615.68,509.21 613.15,507.25 615.55,509.37">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n12" type="priority" x="580.09" y="544.75" incLanes="r11_0" intLanes="" shape="582.49,546.87 580.09,544.75 582.35,547.01">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n13" type="priority" x="544.75" y="580.09" incLanes="r12_0" intLanes="" shape="547.01,582.35 544.75,580.09 546.87,582.49">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n14" type="priority" x="507.25" y="613.15" incLanes="r13_0" intLanes="" shape="509.37,615.55 507.25,613.15 509.21,615.68">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n15" type="priority" x="467.74" y="643.80" incLanes="r14_0" intLanes="" shape="469.70,646.33 467.74,643.80 469.54,646.45">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n16" type="priority" x="426.40" y="671.89" incLanes="r15_0" intLanes="" shape="428.20,674.54 426.40,671.89 428.03,674.64">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n17" type="priority" x="383.37" y="697.34" incLanes="r16_0" intLanes="" shape="385.00,700.09 383.37,697.34 384.82,700.19">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n18" type="priority" x="338.82" y="720.04" incLanes="r17_0" intLanes="" shape="340.27,722.89 338.82,720.04 340.09,722.98">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n19" type="priority" x="292.94" y="739.89" incLanes="r18_0" intLanes="" shape="294.21,742.83 292.94,739.89 294.02,742.90">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n2" type="priority" x="789.50" y="99.74" incLanes="r1_0" intLanes="" shape="792.69,100.04 789.50,99.74 792.66,100.24">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n20" type="priority" x="245.91" y="756.83" incLanes="r19_0" intLanes="" shape="246.99,759.84 245.91,756.83 246.80,759.90">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n21" type="priority" x="197.90" y="770.77" incLanes="r20_0" intLanes="" shape="198.79,773.84 197.90,770.77 198.60,773.89">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n22" type="priority" x="149.11" y="781.68" incLanes="r21_0" intLanes="" shape="149.81,784.80 149.11,781.68 149.61,784.84">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n23" type="priority" x="99.74" y="789.50" incLanes="r22_0" intLanes="" shape="100.24,792.66 99.74,789.50 100.04,792.69">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n24" type="priority" x="49.97" y="794.20" incLanes="r23_0" intLanes="" shape="50.27,797.39 49.97,794.20 50.07,797.40">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n25" type="priority" x="0.00" y="795.77" incLanes="r24_0" intLanes="" shape="0.10,798.97 0.00,795.77 -0.10,798.97">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n26" type="priority" x="-49.97" y="794.20" incLanes="r25_0" intLanes="" shape="-50.07,797.40 -49.97,794.20 -50.27,797.39">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n27" type="priority" x="-99.74" y="789.50" incLanes="r26_0" intLanes="" shape="-100.04,792.69 -99.74,789.50 -100.24,792.66">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n28" type="priority" x="-149.11" y="781.68" incLanes="r27_0" intLanes="" shape="-149.61,784.84 -149.11,781.68 -149.81,784.80">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n29" type="priority" x="-197.90" y="770.77" incLanes="r28_0" intLanes="" shape="-198.60,773.89 -197.90,770.77 -198.79,773.84">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n3" type="priority" x="781.68" y="149.11" incLanes="r2_0" intLanes="" shape="784.84,149.61 781.68,149.11 784.80,149.81">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n30" type="priority" x="-245.91" y="756.83" incLanes="r29_0" intLanes="" shape="-246.80,759.90 -245.91,756.83 -246.99,759.84">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n31" type="priority" x="-292.94" y="739.89" incLanes="r30_0" intLanes="" shape="-294.02,742.90 -292.94,739.89 -294.21,742.83">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n32" type="priority" x="-338.82" y="720.04" incLanes="r31_0" intLanes="" shape="-340.09,722.98 -338.82,720.04 -340.27,722.89">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n33" type="priority" x="-383.37" y="697.34" incLanes="r32_0" intLanes="" shape="-384.82,700.19 -383.37,697.34 -385.00,700.09">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n34" type="priority" x="-426.40" y="671.89" incLanes="r33_0" intLanes="" shape="-428.03,674.64 -426.40,671.89 -428.20,674.54">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n35" type="priority" x="-467.74" y="643.80" incLanes="r34_0" intLanes="" shape="-469.54,646.45 -467.74,643.80 -469.70,646.33">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n36" type="priority" x="-507.25" y="613.15" incLanes="r35_0" intLanes="" shape="-509.21,615.68 -507.25,613.15 -509.37,615.55">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n37" type="priority" x="-544.75" y="580.09" incLanes="r36_0" intLanes="" shape="-546.87,582.49 -544.75,580.09 -547.01,582.35">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n38" type="priority" x="-580.09" y="544.75" incLanes="r37_0" intLanes="" shape="-582.35,547.01 -580.09,544.75 -582.49,546.87">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n39" type="priority" x="-613.15" y="507.25" incLanes="r38_0" intLanes="" shape="-615.55,509.37 -613.15,507.25 -615.68,509.21">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n4" type="priority" x="770.77" y="197.90" incLanes="r3_0" intLanes="" shape="773.89,198.60 770.77,197.90 773.84,198.79">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n40" type="priority" x="-643.80" y="467.74" incLanes="r39_0" intLanes="" shape="-646.33,469.70 -643.80,467.74 -646.45,469.54">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n41" type="priority" x="-671.89" y="426.40" incLanes="r40_0" intLanes="" shape="-674.54,428.20 -671.89,426.40 -674.64,428.03">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n42" type="priority" x="-697.34" y="383.37" incLanes="r41_0" intLanes="" shape="-700.09,385.00 -697.34,383.37 -700.19,384.82">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n43" type="priority" x="-720.04" y="338.82" incLanes="r42_0" intLanes="" shape="-722.89,340.27 -720.04,338.82 -722.98,340.09">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n44" type="priority" x="-739.89" y="292.94" incLanes="r43_0" intLanes="" shape="-742.83,294.21 -739.89,292.94 -742.90,294.02">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n45" type="priority" x="-756.83" y="245.91" incLanes="r44_0" intLanes="" shape="-759.84,246.99 -756.83,245.91 -759.90,246.80">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n46" type="priority" x="-770.77" y="197.90" incLanes="r45_0" intLanes="" shape="-773.84,198.79 -770.77,197.90 -773.89,198.60">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n47" type="priority" x="-781.68" y="149.11" incLanes="r46_0" intLanes="" shape="-784.80,149.81 -781.68,149.11 -784.84,149.61">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n48" type="priority" x="-789.50" y="99.74" incLanes="r47_0" intLanes="" shape="-792.66,100.24 -789.50,99.74 -792.69,100.04">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n49" type="priority" x="-794.20" y="49.97" incLanes="r48_0" intLanes="" shape="-797.39,50.27 -794.20,49.97 -797.40,50.07">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n5" type="priority" x="756.83" y="245.91" incLanes="r4_0" intLanes="" shape="759.90,246.80 756.83,245.91 759.84,246.99">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n50" type="priority" x="-795.77" y="0.00" incLanes="r49_0" intLanes="" shape="-798.97,0.10 -795.77,0.00 -798.97,-0.10">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n51" type="priority" x="-794.20" y="-49.97" incLanes="r50_0" intLanes="" shape="-794.20,-49.97 -797.39,-50.27 -797.40,-50.07">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n52" type="priority" x="-789.50" y="-99.74" incLanes="r51_0" intLanes="" shape="-789.50,-99.74 -792.66,-100.24 -792.69,-100.04">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n53" type="priority" x="-781.68" y="-149.11" incLanes="r52_0" intLanes="" shape="-781.68,-149.11 -784.80,-149.81 -784.84,-149.61">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n54" type="priority" x="-770.77" y="-197.90" incLanes="r53_0" intLanes="" shape="-770.77,-197.90 -773.84,-198.79 -773.89,-198.60">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n55" type="priority" x="-756.83" y="-245.91" incLanes="r54_0" intLanes="" shape="-756.83,-245.91 -759.84,-246.99 -759.90,-246.80">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n56" type="priority" x="-739.89" y="-292.94" incLanes="r55_0" intLanes="" shape="-739.89,-292.94 -742.83,-294.21 -742.90,-294.02">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n57" type="priority" x="-720.04" y="-338.82" incLanes="r56_0" intLanes="" shape="-720.04,-338.82 -722.89,-340.27 -722.98,-340.09">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n58" type="priority" x="-697.34" y="-383.37" incLanes="r57_0" intLanes="" shape="-697.34,-383.37 -700.09,-385.00 -700.19,-384.82">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n59" type="priority" x="-671.89" y="-426.40" incLanes="r58_0" intLanes="" shape="-671.89,-426.40 -674.54,-428.20 -674.64,-428.03">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n6" type="priority" x="739.89" y="292.94" incLanes="r5_0" intLanes="" shape="742.90,294.02 739.89,292.94 742.83,294.21">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n60" type="priority" x="-643.80" y="-467.74" incLanes="r59_0" intLanes="" shape="-643.80,-467.74 -646.33,-469.70 -646.45,-469.54">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n61" type="priority" x="-613.15" y="-507.25" incLanes="r60_0" intLanes="" shape="-613.15,-507.25 -615.55,-509.37 -615.68,-509.21">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n62" type="priority" x="-580.09" y="-544.75" incLanes="r61_0" intLanes="" shape="-580.09,-544.75 -582.35,-547.01 -582.49,-546.87">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n63" type="priority" x="-544.75" y="-580.09" incLanes="r62_0" intLanes="" shape="-544.75,-580.09 -546.87,-582.49 -547.01,-582.35">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n64" type="priority" x="-507.25" y="-613.15" incLanes="r63_0" intLanes="" shape="-507.25,-613.15 -509.21,-615.68 -509.37,-615.55">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n65" type="priority" x="-467.74" y="-643.80" incLanes="r64_0" intLanes="" shape="-467.74,-643.80 -469.54,-646.45 -469.70,-646.33">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n66" type="priority" x="-426.40" y="-671.89" incLanes="r65_0" intLanes="" shape="-426.40,-671.89 -428.03,-674.64 -428.20,-674.54">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n67" type="priority" x="-383.37" y="-697.34" incLanes="r66_0" intLanes="" shape="-383.37,-697.34 -384.82,-700.19 -385.00,-700.09">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n68" type="priority" x="-338.82" y="-720.04" incLanes="r67_0" intLanes="" shape="-338.82,-720.04 -340.09,-722.98 -340.27,-722.89">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n69" type="priority" x="-292.94" y="-739.89" incLanes="r68_0" intLanes="" shape="-292.94,-739.89 -294.02,-742.90 -294.21,-742.83">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n7" type="priority" x="720.04" y="338.82" incLanes="r6_0" intLanes="" shape="722.98,340.09 720.04,338.82 722.89,340.27">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n70" type="priority" x="-245.91" y="-756.83" incLanes="r69_0" intLanes="" shape="-245.91,-756.83 -246.80,-759.90 -246.99,-759.84">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n71" type="priority" x="-197.90" y="-770.77" incLanes="r70_0" intLanes="" shape="-197.90,-770.77 -198.60,-773.89 -198.79,-773.84">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n72" type="priority" x="-149.11" y="-781.68" incLanes="r71_0" intLanes="" shape="-149.11,-781.68 -149.61,-784.84 -149.81,-784.80">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n73" type="priority" x="-99.74" y="-789.50" incLanes="r72_0" intLanes="" shape="-99.74,-789.50 -100.04,-792.69 -100.24,-792.66">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n74" type="priority" x="-49.97" y="-794.20" incLanes="r73_0" intLanes="" shape="-49.97,-794.20 -50.07,-797.40 -50.27,-797.39">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n75" type="priority" x="0.00" y="-795.77" incLanes="r74_0" intLanes="" shape="0.00,-795.77 0.10,-798.97 -0.10,-798.97">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n76" type="priority" x="49.97" y="-794.20" incLanes="r75_0" intLanes="" shape="49.97,-794.20 50.27,-797.39 50.07,-797.40">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n77" type="priority" x="99.74" y="-789.50" incLanes="r76_0" intLanes="" shape="99.74,-789.50 100.24,-792.66 100.04,-792.69">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n78" type="priority" x="149.11" y="-781.68" incLanes="r77_0" intLanes="" shape="149.11,-781.68 149.81,-784.80 149.61,-784.84">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n79" type="priority" x="197.90" y="-770.77" incLanes="r78_0" intLanes="" shape="197.90,-770.77 198.79,-773.84 198.60,-773.89">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n8" type="priority" x="697.34" y="383.37" incLanes="r7_0" intLanes="" shape="700.19,384.82 697.34,383.37 700.09,385.00">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n80" type="priority" x="245.91" y="-756.83" incLanes="r79_0" intLanes="" shape="245.91,-756.83 246.99,-759.84 246.80,-759.90">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n81" type="priority" x="292.94" y="-739.89" incLanes="r80_0" intLanes="" shape="292.94,-739.89 294.21,-742.83 294.02,-742.90">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n82" type="priority" x="338.82" y="-720.04" incLanes="r81_0" intLanes="" shape="338.82,-720.04 340.27,-722.89 340.09,-722.98">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n83" type="priority" x="383.37" y="-697.34" incLanes="r82_0" intLanes="" shape="383.37,-697.34 385.00,-700.09 384.82,-700.19">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n84" type="priority" x="426.40" y="-671.89" incLanes="r83_0" intLanes="" shape="426.40,-671.89 428.20,-674.54 428.03,-674.64">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n85" type="priority" x="467.74" y="-643.80" incLanes="r84_0" intLanes="" shape="467.74,-643.80 469.70,-646.33 469.54,-646.45">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n86" type="priority" x="507.25" y="-613.15" incLanes="r85_0" intLanes="" shape="507.25,-613.15 509.37,-615.55 509.21,-615.68">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n87" type="priority" x="544.75" y="-580.09" incLanes="r86_0" intLanes="" shape="544.75,-580.09 547.01,-582.35 546.87,-582.49">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n88" type="priority" x="580.09" y="-544.75" incLanes="r87_0" intLanes="" shape="580.09,-544.75 582.49,-546.87 582.35,-547.01">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n89" type="priority" x="613.15" y="-507.25" incLanes="r88_0" intLanes="" shape="613.15,-507.25 615.68,-509.21 615.55,-509.37">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n9" type="priority" x="671.89" y="426.40" incLanes="r8_0" intLanes="" shape="674.64,428.03 671.89,426.40 674.54,428.20">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n90" type="priority" x="643.80" y="-467.74" incLanes="r89_0" intLanes="" shape="643.80,-467.74 646.45,-469.54 646.33,-469.70">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n91" type="priority" x="671.89" y="-426.40" incLanes="r90_0" intLanes="" shape="671.89,-426.40 674.64,-428.03 674.54,-428.20">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n92" type="priority" x="697.34" y="-383.37" incLanes="r91_0" intLanes="" shape="697.34,-383.37 700.19,-384.82 700.09,-385.00">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n93" type="priority" x="720.04" y="-338.82" incLanes="r92_0" intLanes="" shape="720.04,-338.82 722.98,-340.09 722.89,-340.27">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n94" type="priority" x="739.89" y="-292.94" incLanes="r93_0" intLanes="" shape="739.89,-292.94 742.90,-294.02 742.83,-294.21">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n95" type="priority" x="756.83" y="-245.91" incLanes="r94_0" intLanes="" shape="756.83,-245.91 759.90,-246.80 759.84,-246.99">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n96" type="priority" x="770.77" y="-197.90" incLanes="r95_0" intLanes="" shape="770.77,-197.90 773.89,-198.60 773.84,-198.79">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n97" type="priority" x="781.68" y="-149.11" incLanes="r96_0" intLanes="" shape="781.68,-149.11 784.84,-149.61 784.80,-149.81">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n98" type="priority" x="789.50" y="-99.74" incLanes="r97_0" intLanes="" shape="789.50,-99.74 792.69,-100.04 792.66,-100.24">
        <request index="0" response="0" foes="0"/>
    </junction>
    <junction id="n99" type="priority" x="794.20" y="-49.97" incLanes="r98_0" intLanes="" shape="794.20,-49.97 797.40,-50.07 797.39,-50.27">
        <request index="0" response="0" foes="0"/>
    </junction>

    <connection from="r0" to="r1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r1" to="r2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r10" to="r11" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r11" to="r12" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r12" to="r13" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r13" to="r14" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r14" to="r15" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r15" to="r16" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r16" to="r17" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r17" to="r18" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r18" to="r19" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r19" to="r20" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r2" to="r3" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r20" to="r21" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r21" to="r22" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r22" to="r23" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r23" to="r24" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r24" to="r25" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r25" to="r26" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r26" to="r27" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r27" to="r28" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r28" to="r29" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r29" to="r30" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r3" to="r4" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r30" to="r31" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r31" to="r32" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r32" to="r33" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r33" to="r34" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r34" to="r35" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r35" to="r36" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r36" to="r37" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r37" to="r38" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r38" to="r39" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r39" to="r40" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r4" to="r5" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r40" to="r41" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r41" to="r42" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r42" to="r43" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r43" to="r44" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r44" to="r45" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r45" to="r46" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r46" to="r47" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r47" to="r48" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r48" to="r49" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r49" to="r50" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r5" to="r6" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r50" to="r51" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r51" to="r52" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r52" to="r53" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r53" to="r54" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r54" to="r55" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r55" to="r56" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r56" to="r57" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r57" to="r58" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r58" to="r59" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r59" to="r60" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r6" to="r7" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r60" to="r61" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r61" to="r62" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r62" to="r63" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r63" to="r64" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r64" to="r65" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r65" to="r66" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r66" to="r67" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r67" to="r68" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r68" to="r69" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r69" to="r70" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r7" to="r8" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r70" to="r71" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r71" to="r72" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r72" to="r73" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r73" to="r74" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r74" to="r75" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r75" to="r76" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r76" to="r77" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r77" to="r78" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r78" to="r79" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r79" to="r80" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r8" to="r9" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r80" to="r81" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r81" to="r82" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r82" to="r83" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r83" to="r84" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r84" to="r85" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r85" to="r86" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r86" to="r87" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r87" to="r88" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r88" to="r89" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r89" to="r90" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r9" to="r10" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r90" to="r91" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r91" to="r92" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r92" to="r93" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r93" to="r94" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r94" to="r95" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r95" to="r96" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r96" to="r97" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r97" to="r98" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r98" to="r99" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="r99" to="r0" fromLane="0" toLane="0" dir="s" state="M"/>

</net>
