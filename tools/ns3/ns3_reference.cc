// ns-3 reference harness for fgw-service's radio model.
//
// One program, nine modes (--mode=curve|step|relay|sweep|replay|speed|facts|per|aggregation); see tools/ns3/README.md.
// It builds the link the radio model imitates: 802.11n at 2.4 GHz (channel 1, 20 MHz), ad-hoc MAC,
// YansWifiChannel with ConstantSpeedPropagationDelay and FriisPropagationLoss, a rate manager
// (Minstrel-HT by default), an error-rate model (TableBased by default) and a UDP constant-bit-rate
// flow of 1400-byte payloads at 70 Mbit/s, with static (pre-filled) ARP caches. Everything else is
// left at ns-3's defaults on purpose: the point is to record what ns-3 itself does.
//
// Written for ns-3 3.44 as shipped by the `ns3` wheel on PyPI; compile with the wheel's defines
// (NS3_LOG_ENABLE, NS3_ASSERT_ENABLE), see tools/ns3/build.sh.

#include "ns3/applications-module.h"
#include "ns3/core-module.h"
#include "ns3/internet-module.h"
#include "ns3/mobility-module.h"
#include "ns3/network-module.h"
#include "ns3/propagation-module.h"
#include "ns3/wifi-module.h"

#include <chrono>
#include <cstdio>
#include <cmath>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

using namespace ns3;

namespace
{

/// Every knob of one link (or of the links of the relay), with ns-3's defaults.
struct LinkSettings
{
    double txPowerDbm{16.0206};       // YansWifiPhy TxPowerStart/TxPowerEnd default (ns-3 3.44)
    double friisFrequencyHz{5.15e9};  // FriisPropagationLossModel::Frequency default (ns-3 3.44)
    std::string minRssiDbm{"-82"};    // ThresholdPreambleDetectionModel::MinimumRssi, or "none"
    double preambleThresholdDb{4.0};  // ThresholdPreambleDetectionModel::Threshold default
    double rxNoiseFigureDb{7.0};      // WifiPhy::RxNoiseFigure default
    std::string rateManager{"minstrel-ht"}; // minstrel-ht | ideal | constant
    int constantMcs{7};               // for rateManager=constant
    std::string errorModel{"table"};  // table (TableBasedErrorRateModel) | yans (YansErrorRateModel)
    double offeredMbps{70.0};         // UDP CBR offered load per flow (the paper's)
    uint32_t payloadBytes{1400};      // UDP payload per packet (the paper's)
    std::string app{"onoff"};         // onoff (OnOffApplication) | udpclient (UdpClient)
};

/// Attribute default of a TypeId, as a string ("?" if unknown).
std::string
AttrDefault(const std::string& typeName, const std::string& attr)
{
    TypeId tid;
    if (!TypeId::LookupByNameFailSafe(typeName, &tid))
    {
        return "?";
    }
    TypeId::AttributeInformation info;
    if (!tid.LookupAttributeByName(attr, &info))
    {
        return "?";
    }
    return info.initialValue->SerializeToString(info.checker);
}

std::string
JoinArgs(int argc, char** argv)
{
    std::ostringstream os;
    for (int i = 0; i < argc; ++i)
    {
        os << (i ? " " : "") << argv[i];
    }
    return os.str();
}

std::string
NowUtc()
{
    std::time_t t = std::time(nullptr);
    char buf[64];
    std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
    return buf;
}

/// Thermal noise ns-3 adds at the receiver, in dBm: k*T*B*NF with ns-3's own Boltzmann constant
/// (1.3803e-23 J/K, InterferenceHelper) and T = 290 K.
double
NoiseDbm(double bandwidthHz, double noiseFigureDb)
{
    const double boltzmann = 1.3803e-23;
    double noiseW = boltzmann * 290.0 * bandwidthHz * std::pow(10.0, noiseFigureDb / 10.0);
    return 10.0 * std::log10(noiseW) + 30.0;
}

/// Per-simulation bookkeeping filled by trace sinks.
struct Probe
{
    // Receiver-side SNR as reported by the PHY (MonitorSnifferRx) for data MPDUs.
    double snrSumDb{0.0};
    uint64_t snrCount{0};
    bool measuring{false};
    // Sender-side data MPDUs per MCS (PhyTxPsduBegin, incl. retransmissions), while measuring.
    std::map<int, uint64_t> mcsTx;
    // Sender-side transmissions per MPDU, keyed by sequence number, and MAC drops by reason.
    std::map<uint16_t, std::pair<Time, uint32_t>> txOfSeq;
    uint64_t firstTx{0};
    uint64_t retryTx{0};
    uint32_t maxTxPerMpdu{0};
    std::map<int, uint64_t> drops;
    // PSDUs carrying data: how many, how many data MPDUs in them, largest, total PSDU bytes.
    uint64_t dataPsdus{0};
    uint64_t dataMpdusInPsdus{0};
    uint64_t maxMpdusInPsdu{0};
    uint64_t dataPsduBytes{0};
    // BlockAckReq frames sent (any rate): a burst of them is ns-3's BlockAckReq stall.
    uint64_t blockAckReqs{0};
};

void
MacDrop(Probe* probe, WifiMacDropReason reason, Ptr<const WifiMpdu> mpdu)
{
    if (probe->measuring && mpdu->GetHeader().IsQosData())
    {
        probe->drops[static_cast<int>(reason)]++;
    }
}

void
SnifferRx(Probe* probe,
          Ptr<const Packet> packet,
          uint16_t /* freq */,
          WifiTxVector txVector,
          MpduInfo /* aMpdu */,
          SignalNoiseDbm sn,
          uint16_t /* staId */)
{
    if (!probe->measuring || txVector.GetModulationClass() != WIFI_MOD_CLASS_HT)
    {
        return;
    }
    WifiMacHeader hdr;
    packet->PeekHeader(hdr);
    if (!hdr.IsQosData())
    {
        return;
    }
    probe->snrSumDb += sn.signal - sn.noise;
    probe->snrCount++;
}

/// Sender side: every PSDU (single MPDU or A-MPDU) handed to the PHY, counted while measuring.
void
PsduTx(Probe* probe, WifiConstPsduMap psdus, WifiTxVector txVector, double /* txPowerW */)
{
    if (!probe->measuring)
    {
        return;
    }
    for (const auto& [staId, psdu] : psdus)
    {
        if (psdu->GetHeader(0).IsBlockAckReq())
        {
            probe->blockAckReqs++;
        }
    }
    if (txVector.GetModulationClass() != WIFI_MOD_CLASS_HT)
    {
        return;
    }
    for (const auto& [staId, psdu] : psdus)
    {
        uint64_t dataInPsdu = 0;
        for (std::size_t i = 0; i < psdu->GetNMpdus(); ++i)
        {
            const WifiMacHeader& hdr = psdu->GetHeader(i);
            if (!hdr.IsQosData())
            {
                continue;
            }
            dataInPsdu++;
            probe->mcsTx[txVector.GetMode().GetMcsValue()]++;
            // A sequence number seen again within 200 ms is a retransmission of the same MPDU
            // (numbers wrap after 4096 MPDUs, about 0.8 s at the highest load).
            uint16_t seq = hdr.GetSequenceNumber();
            Time now = Simulator::Now();
            auto it = probe->txOfSeq.find(seq);
            if (it != probe->txOfSeq.end() && now - it->second.first < MilliSeconds(200))
            {
                probe->retryTx++;
                it->second.first = now;
                it->second.second++;
                probe->maxTxPerMpdu = std::max(probe->maxTxPerMpdu, it->second.second);
            }
            else
            {
                probe->firstTx++;
                probe->txOfSeq[seq] = {now, 1};
                probe->maxTxPerMpdu = std::max(probe->maxTxPerMpdu, 1u);
            }
        }
        if (dataInPsdu > 0)
        {
            probe->dataPsdus++;
            probe->dataMpdusInPsdus += dataInPsdu;
            probe->maxMpdusInPsdu = std::max(probe->maxMpdusInPsdu, dataInPsdu);
            probe->dataPsduBytes += psdu->GetSize();
        }
    }
}

/// Builds the Wi-Fi devices of `nodes` on one fresh YansWifiChannel.
NetDeviceContainer
MakeWifi(const LinkSettings& s, NodeContainer nodes, std::vector<double> txPowersDbm)
{
    YansWifiChannelHelper channel;
    channel.SetPropagationDelay("ns3::ConstantSpeedPropagationDelayModel");
    channel.AddPropagationLoss("ns3::FriisPropagationLossModel",
                               "Frequency",
                               DoubleValue(s.friisFrequencyHz));

    YansWifiPhyHelper phy;
    phy.SetChannel(channel.Create());
    phy.Set("ChannelSettings", StringValue("{1, 20, BAND_2_4GHZ, 0}"));
    phy.Set("RxNoiseFigure", DoubleValue(s.rxNoiseFigureDb));
    if (s.errorModel == "table")
    {
        phy.SetErrorRateModel("ns3::TableBasedErrorRateModel");
    }
    else if (s.errorModel == "yans")
    {
        phy.SetErrorRateModel("ns3::YansErrorRateModel");
    }
    else
    {
        NS_FATAL_ERROR("--errorModel must be table or yans, not " << s.errorModel);
    }
    if (s.minRssiDbm == "none")
    {
        phy.DisablePreambleDetectionModel();
    }
    else
    {
        phy.SetPreambleDetectionModel("ns3::ThresholdPreambleDetectionModel",
                                      "MinimumRssi",
                                      DoubleValue(std::stod(s.minRssiDbm)),
                                      "Threshold",
                                      DoubleValue(s.preambleThresholdDb));
    }

    WifiHelper wifi;
    wifi.SetStandard(WIFI_STANDARD_80211n);
    if (s.rateManager == "minstrel-ht")
    {
        wifi.SetRemoteStationManager("ns3::MinstrelHtWifiManager");
    }
    else if (s.rateManager == "ideal")
    {
        wifi.SetRemoteStationManager("ns3::IdealWifiManager");
    }
    else if (s.rateManager == "constant")
    {
        std::string mode = "HtMcs" + std::to_string(s.constantMcs);
        wifi.SetRemoteStationManager("ns3::ConstantRateWifiManager",
                                     "DataMode",
                                     StringValue(mode));
    }
    else
    {
        NS_FATAL_ERROR("--rateManager must be minstrel-ht, ideal or constant, not "
                       << s.rateManager);
    }

    WifiMacHelper mac;
    mac.SetType("ns3::AdhocWifiMac");

    NetDeviceContainer devices;
    for (uint32_t i = 0; i < nodes.GetN(); ++i)
    {
        phy.Set("TxPowerStart", DoubleValue(txPowersDbm[i]));
        phy.Set("TxPowerEnd", DoubleValue(txPowersDbm[i]));
        devices.Add(wifi.Install(phy, mac, nodes.Get(i)));
    }
    return devices;
}

void
SetPosition(Ptr<Node> node, Vector v)
{
    node->GetObject<MobilityModel>()->SetPosition(v);
}

void
AddMobility(NodeContainer nodes, const std::vector<Vector>& positions)
{
    MobilityHelper mobility;
    Ptr<ListPositionAllocator> alloc = CreateObject<ListPositionAllocator>();
    for (const auto& p : positions)
    {
        alloc->Add(p);
    }
    mobility.SetPositionAllocator(alloc);
    mobility.SetMobilityModel("ns3::ConstantPositionMobilityModel");
    mobility.Install(nodes);
}

/// Installs a CBR UDP sender on `src` towards `dst:port` and a PacketSink on `dstNode`.
Ptr<PacketSink>
AddFlow(const LinkSettings& s,
        Ptr<Node> src,
        Ptr<Node> dstNode,
        Ipv4Address dst,
        uint16_t port,
        double startS,
        double stopS)
{
    PacketSinkHelper sinkHelper("ns3::UdpSocketFactory",
                                InetSocketAddress(Ipv4Address::GetAny(), port));
    ApplicationContainer sinkApp = sinkHelper.Install(dstNode);
    sinkApp.Start(Seconds(0.0));
    ApplicationContainer srcApp;
    if (s.app == "onoff")
    {
        OnOffHelper onoff("ns3::UdpSocketFactory", InetSocketAddress(dst, port));
        onoff.SetConstantRate(DataRate(static_cast<uint64_t>(s.offeredMbps * 1e6)),
                              s.payloadBytes);
        srcApp = onoff.Install(src);
    }
    else if (s.app == "udpclient")
    {
        UdpClientHelper client(dst, port);
        client.SetAttribute("MaxPackets", UintegerValue(0));
        client.SetAttribute("PacketSize", UintegerValue(s.payloadBytes));
        client.SetAttribute("Interval",
                            TimeValue(Seconds(s.payloadBytes * 8.0 / (s.offeredMbps * 1e6))));
        srcApp = client.Install(src);
    }
    else
    {
        NS_FATAL_ERROR("--app must be onoff or udpclient, not " << s.app);
    }
    srcApp.Start(Seconds(startS));
    srcApp.Stop(Seconds(stopS));
    return DynamicCast<PacketSink>(sinkApp.Get(0));
}

/// Schedules reads of a byte counter at `t0, t0+bin, ...`; fills Mbit/s per bin.
void
SampleCounter(std::function<uint64_t()> bytes,
              double t0S,
              double binS,
              int nBins,
              std::vector<double>* mbps)
{
    mbps->assign(nBins, 0.0);
    auto last = std::make_shared<uint64_t>(0);
    Simulator::Schedule(Seconds(t0S), [bytes, last]() { *last = bytes(); });
    for (int i = 0; i < nBins; ++i)
    {
        Simulator::Schedule(Seconds(t0S + (i + 1) * binS), [bytes, last, mbps, i, binS]() {
            uint64_t now = bytes();
            (*mbps)[i] = (now - *last) * 8.0 / binS / 1e6;
            *last = now;
        });
    }
}

/// SampleCounter on the bytes a PacketSink has received.
void
SampleBins(Ptr<PacketSink> sink, double t0S, double binS, int nBins, std::vector<double>* mbps)
{
    SampleCounter([sink]() { return sink->GetTotalRx(); }, t0S, binS, nBins, mbps);
}

/// Result of one static-link simulation.
struct PointResult
{
    std::vector<double> perSecondMbps;
    double snrDb{0.0};        // mean PHY-reported SNR of received data MPDUs, or computed
    bool snrFromPhy{false};
    double snrComputedDb{0.0}; // Friis CalcRxPower - noise, with ns-3's constants
    std::map<int, uint64_t> mcsTx;
    uint64_t firstTx{0};
    uint64_t retryTx{0};
    uint32_t maxTxPerMpdu{0};
    std::map<int, uint64_t> drops;
    uint64_t dataPsdus{0};
    uint64_t dataMpdusInPsdus{0};
    uint64_t blockAckReqs{0};
    double wallS{0.0};
    double simS{0.0};
};

/// Creates the two-node link and its flow. Returns the devices; fills `probe` hooks.
struct TwoNode
{
    NodeContainer nodes;
    NetDeviceContainer devices;
    Ptr<PacketSink> sink;
};

TwoNode
BuildTwoNode(const LinkSettings& s, double distanceM, double appStartS, double stopS, Probe* probe)
{
    TwoNode t;
    t.nodes.Create(2);
    AddMobility(t.nodes, {Vector(0, 0, 0), Vector(distanceM, 0, 0)});
    t.devices = MakeWifi(s, t.nodes, {s.txPowerDbm, s.txPowerDbm});
    InternetStackHelper internet;
    internet.Install(t.nodes);
    Ipv4AddressHelper ipv4;
    ipv4.SetBase("10.1.1.0", "255.255.255.0");
    Ipv4InterfaceContainer ifaces = ipv4.Assign(t.devices);
    // Static ARP: without it a flow that starts on a dead link stays dead for ARP's DeadTimeout.
    NeighborCacheHelper neighbors;
    neighbors.PopulateNeighborCache();
    t.sink = AddFlow(s, t.nodes.Get(0), t.nodes.Get(1), ifaces.GetAddress(1), 9, appStartS, stopS);

    Ptr<WifiNetDevice> rxDev = DynamicCast<WifiNetDevice>(t.devices.Get(1));
    Ptr<WifiNetDevice> txDev = DynamicCast<WifiNetDevice>(t.devices.Get(0));
    rxDev->GetPhy()->TraceConnectWithoutContext("MonitorSnifferRx", MakeBoundCallback(&SnifferRx, probe));
    txDev->GetPhy()->TraceConnectWithoutContext("PhyTxPsduBegin", MakeBoundCallback(&PsduTx, probe));
    txDev->GetMac()->TraceConnectWithoutContext("DroppedMpdu", MakeBoundCallback(&MacDrop, probe));
    return t;
}

double
ComputedSnrDb(const LinkSettings& s, double distanceM)
{
    Ptr<FriisPropagationLossModel> friis = CreateObject<FriisPropagationLossModel>();
    friis->SetAttribute("Frequency", DoubleValue(s.friisFrequencyHz));
    Ptr<ConstantPositionMobilityModel> a = CreateObject<ConstantPositionMobilityModel>();
    Ptr<ConstantPositionMobilityModel> b = CreateObject<ConstantPositionMobilityModel>();
    a->SetPosition(Vector(0, 0, 0));
    b->SetPosition(Vector(distanceM, 0, 0));
    double rx = friis->CalcRxPower(s.txPowerDbm, a, b);
    return rx - NoiseDbm(20e6, s.rxNoiseFigureDb);
}

PointResult
RunPoint(const LinkSettings& s, double distanceM, double warmupS, double seconds, uint32_t run)
{
    RngSeedManager::SetSeed(1);
    RngSeedManager::SetRun(run);
    // Automatic stream numbers are global and survive Simulator::Destroy; reset them so each
    // simulation point is the same whether run alone or inside a sweep.
    RngSeedManager::ResetNextStreamIndex();
    Probe probe;
    const double appStart = 0.0;
    const double stop = warmupS + seconds;
    TwoNode t = BuildTwoNode(s, distanceM, appStart, stop + 1.0, &probe);
    PointResult r;
    SampleBins(t.sink, warmupS, 1.0, static_cast<int>(std::lround(seconds)), &r.perSecondMbps);
    Simulator::Schedule(Seconds(warmupS), [&probe]() { probe.measuring = true; });
    Simulator::Stop(Seconds(stop + 1e-6));
    auto w0 = std::chrono::steady_clock::now();
    Simulator::Run();
    auto w1 = std::chrono::steady_clock::now();
    Simulator::Destroy();
    r.wallS = std::chrono::duration<double>(w1 - w0).count();
    r.simS = stop;
    r.snrComputedDb = ComputedSnrDb(s, distanceM);
    if (probe.snrCount > 0)
    {
        r.snrDb = probe.snrSumDb / probe.snrCount;
        r.snrFromPhy = true;
    }
    else
    {
        r.snrDb = r.snrComputedDb;
    }
    r.mcsTx = probe.mcsTx;
    r.firstTx = probe.firstTx;
    r.retryTx = probe.retryTx;
    r.maxTxPerMpdu = probe.maxTxPerMpdu;
    r.drops = probe.drops;
    r.dataPsdus = probe.dataPsdus;
    r.dataMpdusInPsdus = probe.dataMpdusInPsdus;
    r.blockAckReqs = probe.blockAckReqs;
    return r;
}

std::string
McsMix(const std::map<int, uint64_t>& m, int* top)
{
    uint64_t total = 0;
    uint64_t best = 0;
    *top = -1;
    for (const auto& [mcs, n] : m)
    {
        total += n;
        if (n > best)
        {
            best = n;
            *top = mcs;
        }
    }
    std::ostringstream os;
    bool first = true;
    for (const auto& [mcs, n] : m)
    {
        os << (first ? "" : ";") << mcs << ":" << std::fixed << std::setprecision(3)
           << static_cast<double>(n) / total;
        first = false;
    }
    return os.str();
}

void
WriteSettingsHeader(std::ostream& os,
                    const LinkSettings& s,
                    const std::string& mode,
                    const std::string& cmdline)
{
    os << "# fgw-service ns-3 reference (tools/ns3/ns3_reference.cc), mode=" << mode << "\n";
    os << "# ns-3 version: 3.44 (PyPI wheel ns3-3.44.post0), generated " << NowUtc() << "\n";
    os << "# command: " << cmdline << "\n";
    os << "# standard=802.11n channel=1 (2412 MHz) width=20MHz band=2.4GHz mac=ns3::AdhocWifiMac\n";
    os << "# channel=YansWifiChannel delay=ConstantSpeedPropagationDelayModel"
          " loss=FriisPropagationLossModel friis_frequency_hz="
       << std::setprecision(10) << s.friisFrequencyHz << " (SystemLoss="
       << AttrDefault("ns3::FriisPropagationLossModel", "SystemLoss")
       << ", MinLoss=" << AttrDefault("ns3::FriisPropagationLossModel", "MinLoss") << ")\n";
    os << "# tx_power_dbm=" << s.txPowerDbm << " (TxPowerStart=TxPowerEnd, TxGain=RxGain="
       << AttrDefault("ns3::WifiPhy", "TxGain") << " dB) rx_noise_figure_db=" << s.rxNoiseFigureDb
       << " noise_dbm=" << std::setprecision(6) << NoiseDbm(20e6, s.rxNoiseFigureDb) << "\n";
    os << "# preamble_detection="
       << (s.minRssiDbm == "none" ? std::string("disabled")
                                  : "ThresholdPreambleDetectionModel MinimumRssi=" + s.minRssiDbm +
                                        " dBm Threshold=" + std::to_string(s.preambleThresholdDb) +
                                        " dB")
       << "\n";
    os << "# rate_manager=" << s.rateManager
       << (s.rateManager == "constant" ? " mcs=" + std::to_string(s.constantMcs) : "")
       << " error_model=" << (s.errorModel == "table" ? "TableBasedErrorRateModel" : "YansErrorRateModel")
       << "\n";
    os << "# traffic: UDP CBR " << s.offeredMbps << " Mbit/s per flow, payload "
       << s.payloadBytes << " bytes, app=" << s.app
       << ", throughput = UDP payload bytes received by PacketSink; ARP caches pre-filled"
          " (NeighborCacheHelper); Ipv4AddressHelper's default root queue disc left in place\n";
    os << "# MAC defaults: BE_MaxAmpduSize=" << AttrDefault("ns3::WifiMac", "BE_MaxAmpduSize")
       << " BE_MaxAmsduSize=" << AttrDefault("ns3::WifiMac", "BE_MaxAmsduSize")
       << " FrameRetryLimit=" << AttrDefault("ns3::WifiMac", "FrameRetryLimit")
       << " WifiMacQueue MaxSize=" << AttrDefault("ns3::WifiMacQueue", "MaxSize")
       << " MaxDelay=" << AttrDefault("ns3::WifiMacQueue", "MaxDelay") << "\n";
    os << "# guard interval: HtConfiguration ShortGuardIntervalSupported="
       << AttrDefault("ns3::HtConfiguration", "ShortGuardIntervalSupported") << "\n";
}

// ------------------------------------------------------------------------------------------
// Modes
// ------------------------------------------------------------------------------------------

int
ModeCurve(const LinkSettings& s,
          double fromM,
          double toM,
          double stepM,
          double warmupS,
          double seconds,
          uint32_t run,
          const std::string& out,
          const std::string& cmdline)
{
    std::ostringstream body;
    double totalWall = 0.0;
    double totalSim = 0.0;
    double maxSnrDiff = 0.0;
    int n = static_cast<int>(std::floor((toM - fromM) / stepM + 1e-9)) + 1;
    for (int i = 0; i < n; ++i)
    {
        double d = fromM + i * stepM;
        PointResult r = RunPoint(s, d, warmupS, seconds, run);
        totalWall += r.wallS;
        totalSim += r.simS;
        if (r.snrFromPhy)
        {
            maxSnrDiff = std::max(maxSnrDiff, std::fabs(r.snrDb - r.snrComputedDb));
        }
        double sum = 0.0;
        double mn = 1e300;
        double mx = -1e300;
        for (double v : r.perSecondMbps)
        {
            sum += v;
            mn = std::min(mn, v);
            mx = std::max(mx, v);
        }
        double mean = sum / r.perSecondMbps.size();
        int top = -1;
        std::string mix = McsMix(r.mcsTx, &top);
        body << std::fixed << std::setprecision(1) << d << "," << std::setprecision(3) << r.snrDb
             << "," << mean << "," << mn << "," << mx << "," << top << "," << mix << ","
             << (r.firstTx ? static_cast<double>(r.firstTx + r.retryTx) / r.firstTx : 0.0) << ","
             << r.maxTxPerMpdu << "," << r.drops[WIFI_MAC_DROP_REACHED_RETRY_LIMIT] / seconds
             << "," << r.drops[WIFI_MAC_DROP_EXPIRED_LIFETIME] / seconds << ","
             << r.drops[WIFI_MAC_DROP_FAILED_ENQUEUE] / seconds << ","
             << (r.dataPsdus ? static_cast<double>(r.dataMpdusInPsdus) / r.dataPsdus : 0.0)
             << "," << r.blockAckReqs / seconds << "\n";
        std::cerr << "distance " << d << " m snr " << r.snrDb << " dB mean " << mean
                  << " Mbit/s (wall " << std::setprecision(2) << r.wallS << " s)\n";
    }
    std::ofstream f(out);
    WriteSettingsHeader(f, s, "curve", cmdline);
    f << "# distances " << fromM << ".." << toM << " step " << stepM << " m; each distance a fresh"
      << " simulation (RngSeed=1, RngRun=" << run << "), app starts at 0 s, warm-up " << warmupS
      << " s, then " << seconds << " measured 1-s bins\n";
    f << "# snr_db: mean signal-noise of received data MPDUs as reported by the receiver's PHY"
         " (MonitorSnifferRx); where nothing was received, Friis CalcRxPower minus noise_dbm."
         " Max |PHY - computed| over this file: "
      << std::setprecision(4) << maxSnrDiff << " dB\n";
    f << "# mean/min/max_mbps: over the measured 1-s bins of received UDP payload\n";
    f << "# top_mcs: HT MCS of most data MPDUs sent in the measured window (-1: none);"
         " mcs_mix: share of transmitted data MPDUs per MCS (incl. retries)\n";
    f << "# tx_per_mpdu: data MPDU transmissions / distinct MPDUs (same sequence number again"
         " within 200 ms = retransmission);"
         " max_tx_per_mpdu: most transmissions of one MPDU seen; drop_retry_per_s,"
         " drop_lifetime_per_s, drop_enqueue_per_s: WifiMac DroppedMpdu of data MPDUs per"
         " measured second, by reason (retry limit, WifiMacQueue MaxDelay, queue full);"
         " mpdus_per_psdu: mean data MPDUs per transmitted PSDU (A-MPDU size); bar_per_s:"
         " BlockAckReq frames sent per measured second (hundreds per second = the link is stuck"
         " repeating a BlockAckReq, see docs/ns3-reference.md)\n";
    f << "# ns-3 speed: " << std::setprecision(4) << totalSim << " simulated link-seconds in "
      << totalWall << " wall-seconds (" << totalSim / totalWall << " link-s/s)\n";
    f << "distance_m,snr_db,mean_mbps,min_mbps,max_mbps,top_mcs,mcs_mix,tx_per_mpdu,"
         "max_tx_per_mpdu,drop_retry_per_s,drop_lifetime_per_s,drop_enqueue_per_s,mpdus_per_psdu,"
         "bar_per_s\n";
    f << body.str();
    std::cerr << "wrote " << out << " (" << totalSim / totalWall << " link-s/s)\n";
    return 0;
}

/// Distance at time t on a piecewise-linear (t, d) path; held before the first and after the
/// last point.
double
PathDistance(const std::vector<std::pair<double, double>>& path, double t)
{
    if (t <= path.front().first)
    {
        return path.front().second;
    }
    for (size_t i = 1; i < path.size(); ++i)
    {
        if (t <= path[i].first)
        {
            auto [t0, d0] = path[i - 1];
            auto [t1, d1] = path[i];
            return t1 > t0 ? d0 + (d1 - d0) * (t - t0) / (t1 - t0) : d1;
        }
    }
    return path.back().second;
}

/// "t:d,t:d,...", times increasing, distances positive.
std::vector<std::pair<double, double>>
ParsePath(const std::string& text)
{
    std::vector<std::pair<double, double>> path;
    if (text.empty())
    {
        return path;
    }
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ','))
    {
        auto colon = item.find(':');
        if (colon == std::string::npos)
        {
            throw std::invalid_argument("--path: expected t_s:distance_m, got '" + item + "'");
        }
        double t = std::stod(item.substr(0, colon));
        double d = std::stod(item.substr(colon + 1));
        if (!(d > 0) || (!path.empty() && !(t >= path.back().first)))
        {
            throw std::invalid_argument("--path: times must increase and distances be > 0 ('" +
                                        item + "')");
        }
        path.emplace_back(t, d);
    }
    return path;
}

int
ModeStep(const LinkSettings& s,
         double fromM,
         double toM,
         double atS,
         double seconds,
         double binS,
         int runs,
         uint32_t firstRun,
         const std::vector<std::pair<double, double>>& path,
         double pathDtS,
         const std::string& out,
         const std::string& cmdline)
{
    int nBins = static_cast<int>(std::lround(seconds / binS));
    if (!path.empty())
    {
        fromM = path.front().second;
    }
    std::vector<std::vector<double>> all;
    std::vector<std::vector<double>> allMcs; // mean MCS of data MPDUs sent per bin, NaN if none
    std::vector<std::vector<double>> allBars; // BlockAckReq frames sent per second, per bin
    for (int k = 0; k < runs; ++k)
    {
        RngSeedManager::SetSeed(1);
        RngSeedManager::SetRun(firstRun + k);
        RngSeedManager::ResetNextStreamIndex();
        Probe probe;
        TwoNode t = BuildTwoNode(s, fromM, 0.0, seconds + 1.0, &probe);
        std::vector<double> bins;
        SampleBins(t.sink, 0.0, binS, nBins, &bins);
        probe.measuring = true;
        auto mcsBins = std::make_shared<std::vector<double>>(nBins, std::nan(""));
        auto prev = std::make_shared<std::pair<double, double>>(0.0, 0.0);
        auto barBins = std::make_shared<std::vector<double>>(nBins, 0.0);
        auto prevBars = std::make_shared<uint64_t>(0);
        for (int i = 0; i < nBins; ++i)
        {
            Simulator::Schedule(Seconds((i + 1) * binS), [&probe, barBins, prevBars, i, binS]() {
                (*barBins)[i] = (probe.blockAckReqs - *prevBars) / binS;
                *prevBars = probe.blockAckReqs;
            });
            Simulator::Schedule(Seconds((i + 1) * binS), [&probe, mcsBins, prev, i]() {
                double weighted = 0.0;
                double count = 0.0;
                for (const auto& [mcs, n] : probe.mcsTx)
                {
                    weighted += static_cast<double>(mcs) * n;
                    count += n;
                }
                if (count > prev->second)
                {
                    (*mcsBins)[i] = (weighted - prev->first) / (count - prev->second);
                }
                *prev = {weighted, count};
            });
        }
        Ptr<Node> far = t.nodes.Get(1);
        if (path.empty())
        {
            Simulator::Schedule(Seconds(atS), &SetPosition, far, Vector(toM, 0, 0));
        }
        else
        {
            // A flown distance: piecewise linear between the (t, d) points, sampled every
            // pathDtS (the way the radio model is fed the flight simulation's samples).
            int nSteps = static_cast<int>(std::lround(seconds / pathDtS));
            for (int i = 1; i <= nSteps; ++i)
            {
                Simulator::Schedule(Seconds(i * pathDtS), &SetPosition, far,
                                    Vector(PathDistance(path, i * pathDtS), 0, 0));
            }
        }
        Simulator::Stop(Seconds(seconds + 1e-6));
        Simulator::Run();
        Simulator::Destroy();
        all.push_back(bins);
        allMcs.push_back(*mcsBins);
        allBars.push_back(*barBins);
        std::cerr << "step run " << firstRun + k << " done\n";
    }
    std::ofstream f(out);
    WriteSettingsHeader(f, s, "step", cmdline);
    if (path.empty())
    {
        f << "# distance " << fromM << " m until t=" << atS << " s, then " << toM
          << " m (MobilityModel::SetPosition);";
    }
    else
    {
        f << "# distance along the path (t_s:distance_m, piecewise linear, held after the last"
          << " point), set every " << pathDtS << " s (MobilityModel::SetPosition);";
    }
    f << " app starts at t=0; bins of " << binS << " s; " << runs
      << " runs (RngSeed=1, RngRun=" << firstRun << ".." << firstRun + runs - 1
      << "), mbps = mean over runs, mbps_runK = run K; mcs_mean = mean HT MCS of the data MPDUs"
      << " the sender transmitted in the bin (incl. retries and sampling), averaged over the runs"
      << " that transmitted in it; bar_per_s = BlockAckReq frames sent per second in the bin,"
      << " mean over runs\n";
    double lastM = path.empty() ? toM : path.back().second;
    f << (path.empty() ? "# snr_db before/after the step: "
                       : "# snr_db at the first/last distance: ")
      << std::setprecision(4) << ComputedSnrDb(s, fromM) << " / " << ComputedSnrDb(s, lastM)
      << " (Friis CalcRxPower minus noise_dbm)\n";
    f << "t_start_s,mbps,mcs_mean,bar_per_s";
    for (int k = 0; k < runs; ++k)
    {
        f << ",mbps_run" << firstRun + k;
    }
    f << "\n";
    for (int i = 0; i < nBins; ++i)
    {
        double mean = 0.0;
        for (const auto& b : all)
        {
            mean += b[i];
        }
        mean /= runs;
        double mcsSum = 0.0;
        int mcsN = 0;
        for (const auto& m : allMcs)
        {
            if (!std::isnan(m[i]))
            {
                mcsSum += m[i];
                mcsN++;
            }
        }
        f << std::fixed << std::setprecision(2) << i * binS << "," << std::setprecision(3) << mean
          << ",";
        if (mcsN > 0)
        {
            f << mcsSum / mcsN;
        }
        double bars = 0.0;
        for (const auto& b : allBars)
        {
            bars += b[i] / runs;
        }
        f << "," << bars;
        for (const auto& b : all)
        {
            f << "," << b[i];
        }
        f << "\n";
    }
    std::cerr << "wrote " << out << "\n";
    return 0;
}

/// Backhaul -> FGW -> FAP1 (and FAP2), one independent YansWifiChannel per link, IP forwarding
/// at the FGW, one UDP flow from the Backhaul to each FAP through the FGW. With one FAP this is
/// the asymmetric scenario's chain.
int
ModeRelay(const LinkSettings& s,
          const std::vector<Vector>& fgwPositions,
          Vector backhaul,
          const std::vector<Vector>& faps,
          double backhaulTxDbm,
          double warmupS,
          double seconds,
          uint32_t firstRun,
          int runs,
          const std::string& out,
          const std::string& cmdline)
{
    std::ostringstream body;
    const size_t nFaps = faps.size();
    auto dist = [](Vector a, Vector b) { return CalculateDistance(a, b); };
    LinkSettings sb = s;
    sb.txPowerDbm = backhaulTxDbm;
    // Each position, and with runs > 1 each run of it (RngRun firstRun..), a fresh simulation.
    std::vector<std::pair<Vector, uint32_t>> sims;
    for (const auto& p : fgwPositions)
    {
        for (int k = 0; k < runs; ++k)
        {
            sims.emplace_back(p, firstRun + static_cast<uint32_t>(k));
        }
    }
    for (const auto& [pos, run] : sims)
    {
        RngSeedManager::SetSeed(1);
        RngSeedManager::SetRun(run);
        RngSeedManager::ResetNextStreamIndex();
        NodeContainer nodes;
        nodes.Create(2 + nFaps); // 0 backhaul, 1 fgw, 2.. faps
        std::vector<Vector> positions = {backhaul, pos};
        positions.insert(positions.end(), faps.begin(), faps.end());
        AddMobility(nodes, positions);
        InternetStackHelper internet;
        internet.Install(nodes);
        Ipv4AddressHelper ipv4;
        NetDeviceContainer l0 =
            MakeWifi(s, NodeContainer(nodes.Get(0), nodes.Get(1)), {backhaulTxDbm, s.txPowerDbm});
        ipv4.SetBase("10.1.1.0", "255.255.255.0");
        ipv4.Assign(l0);
        // Data the FGW receives on its backhaul device (MacRx: MSDUs handed up), in payload bytes.
        auto fgwRx = std::make_shared<uint64_t>(0);
        const uint32_t payload = s.payloadBytes;
        DynamicCast<WifiNetDevice>(l0.Get(1))->GetMac()->TraceConnectWithoutContext(
            "MacRx",
            Callback<void, Ptr<const Packet>>([fgwRx, payload](Ptr<const Packet> p) {
                if (p->GetSize() >= payload)
                {
                    *fgwRx += payload;
                }
            }));
        std::vector<Ipv4Address> fapAddr;
        for (size_t k = 0; k < nFaps; ++k)
        {
            NetDeviceContainer lk = MakeWifi(s,
                                             NodeContainer(nodes.Get(1), nodes.Get(2 + k)),
                                             {s.txPowerDbm, s.txPowerDbm});
            std::string base = "10.1." + std::to_string(2 + k) + ".0";
            ipv4.SetBase(base.c_str(), "255.255.255.0");
            fapAddr.push_back(ipv4.Assign(lk).GetAddress(1));
        }
        Ipv4GlobalRoutingHelper::PopulateRoutingTables();
        NeighborCacheHelper neighbors;
        neighbors.PopulateNeighborCache();
        double stop = warmupS + seconds;
        int n = static_cast<int>(std::lround(seconds));
        std::vector<std::vector<double>> bins(nFaps);
        std::vector<double> fgwBins;
        SampleCounter([fgwRx]() { return *fgwRx; }, warmupS, 1.0, n, &fgwBins);
        for (size_t k = 0; k < nFaps; ++k)
        {
            Ptr<PacketSink> sink = AddFlow(s, nodes.Get(0), nodes.Get(2 + k), fapAddr[k],
                                           static_cast<uint16_t>(9 + k), 0.0, stop + 1);
            SampleBins(sink, warmupS, 1.0, n, &bins[k]);
        }
        Simulator::Stop(Seconds(stop + 1e-6));
        Simulator::Run();
        Simulator::Destroy();
        std::vector<double> means(nFaps, 0.0);
        for (int i = 0; i < n; ++i)
        {
            body << std::fixed << std::setprecision(1) << pos.x << "," << pos.y << ","
                 << dist(pos, backhaul);
            for (size_t k = 0; k < 2; ++k)
            {
                body << ",";
                if (k < nFaps)
                {
                    body << dist(pos, faps[k]);
                }
            }
            body << "," << std::setprecision(3) << ComputedSnrDb(sb, dist(pos, backhaul));
            for (size_t k = 0; k < 2; ++k)
            {
                body << ",";
                if (k < nFaps)
                {
                    body << ComputedSnrDb(s, dist(pos, faps[k]));
                }
            }
            body << "," << std::setprecision(1) << warmupS + i << std::setprecision(3) << ","
                 << fgwBins[i];
            for (size_t k = 0; k < 2; ++k)
            {
                body << ",";
                if (k < nFaps)
                {
                    body << bins[k][i];
                    means[k] += bins[k][i] / n;
                }
            }
            if (runs > 1)
            {
                body << "," << run;
            }
            body << "\n";
        }
        std::cerr << "FGW (" << pos.x << "," << pos.y << ") run " << run << ":";
        for (size_t k = 0; k < nFaps; ++k)
        {
            std::cerr << " FAP" << k + 1 << " " << means[k];
        }
        std::cerr << " Mbit/s\n";
    }
    std::ofstream f(out);
    WriteSettingsHeader(f, s, "relay", cmdline);
    f << "# nodes: backhaul (" << backhaul.x << "," << backhaul.y << ")";
    for (size_t k = 0; k < nFaps; ++k)
    {
        f << ", fap" << k + 1 << " (" << faps[k].x << "," << faps[k].y << ")";
    }
    f << ", all at z=0; backhaul tx power " << backhaulTxDbm << " dBm, FGW and FAPs "
      << s.txPowerDbm << " dBm\n";
    f << "# " << 1 + nFaps << " independent YansWifiChannels (backhaul-fgw and fgw-fapK; the FGW"
         " has one device per link), static routes by Ipv4GlobalRoutingHelper, IP forwarding at"
         " the FGW; one UDP flow of "
      << s.offeredMbps << " Mbit/s from the backhaul to each FAP (the backhaul link is offered "
      << nFaps * s.offeredMbps << " Mbit/s)\n";
    if (runs > 1)
    {
        f << "# each FGW position run " << runs << " times, each run a fresh simulation (RngSeed=1,"
          << " RngRun=" << firstRun << ".." << firstRun + runs - 1 << ", column run), warm-up ";
    }
    else
    {
        f << "# each FGW position a fresh simulation (RngSeed=1, RngRun=" << firstRun
          << "), warm-up ";
    }
    f << warmupS << " s, then " << seconds << " 1-s bins; t_start_s = bin start;"
      << " empty fields: no such FAP\n";
    f << "# snr_*_db: Friis CalcRxPower minus noise_dbm at the receiver of each hop;"
         " fgw_rx_mbps: UDP payload the FGW received from the backhaul (all flows; MacRx of its"
         " backhaul device); fapK_mbps: UDP payload received by FAP K's sink\n";
    f << "fgw_x_m,fgw_y_m,d_backhaul_m,d_fap1_m,d_fap2_m,snr_backhaul_db,snr_fap1_db,snr_fap2_db,"
         "t_start_s,fgw_rx_mbps,fap1_mbps,fap2_mbps"
      << (runs > 1 ? ",run\n" : "\n");
    f << body.str();
    std::cerr << "wrote " << out << "\n";
    return 0;
}

/// The paper's preliminary study: Backhaul -> FGW and FGW -> FAP as two independent links (one
/// channel and one UDP flow each), the FGW jumping `step` every `dwellS` seconds from `start`;
/// the links keep their state (Minstrel-HT, queues, Block Ack) from one position to the next.
int
ModeSweep(const LinkSettings& s,
          Vector backhaul,
          Vector fap,
          Vector start,
          Vector step,
          int steps,
          double dwellS,
          double backhaulTxDbm,
          int runs,
          uint32_t firstRun,
          const std::string& out,
          const std::string& cmdline)
{
    auto dist = [](Vector a, Vector b) { return CalculateDistance(a, b); };
    LinkSettings sb = s;
    sb.txPowerDbm = backhaulTxDbm;
    const double total = steps * dwellS;
    const int nBins = static_cast<int>(std::lround(total / dwellS));
    std::vector<std::vector<double>> bh(runs);
    std::vector<std::vector<double>> fp(runs);
    for (int k = 0; k < runs; ++k)
    {
        RngSeedManager::SetSeed(1);
        RngSeedManager::SetRun(firstRun + k);
        RngSeedManager::ResetNextStreamIndex();
        NodeContainer nodes;
        nodes.Create(3); // 0 backhaul, 1 fgw, 2 fap
        AddMobility(nodes, {backhaul, start, fap});
        InternetStackHelper internet;
        internet.Install(nodes);
        NetDeviceContainer l0 =
            MakeWifi(s, NodeContainer(nodes.Get(0), nodes.Get(1)), {backhaulTxDbm, s.txPowerDbm});
        NetDeviceContainer l1 =
            MakeWifi(s, NodeContainer(nodes.Get(1), nodes.Get(2)), {s.txPowerDbm, s.txPowerDbm});
        Ipv4AddressHelper ipv4;
        ipv4.SetBase("10.1.1.0", "255.255.255.0");
        Ipv4InterfaceContainer i0 = ipv4.Assign(l0);
        ipv4.SetBase("10.1.2.0", "255.255.255.0");
        Ipv4InterfaceContainer i1 = ipv4.Assign(l1);
        NeighborCacheHelper neighbors;
        neighbors.PopulateNeighborCache();
        Ptr<PacketSink> sinkBh =
            AddFlow(s, nodes.Get(0), nodes.Get(1), i0.GetAddress(1), 9, 0.0, total + 1);
        Ptr<PacketSink> sinkFap =
            AddFlow(s, nodes.Get(1), nodes.Get(2), i1.GetAddress(1), 10, 0.0, total + 1);
        SampleBins(sinkBh, 0.0, dwellS, nBins, &bh[k]);
        SampleBins(sinkFap, 0.0, dwellS, nBins, &fp[k]);
        for (int i = 1; i < steps; ++i)
        {
            Vector p(start.x + i * step.x, start.y + i * step.y, start.z + i * step.z);
            Simulator::Schedule(Seconds(i * dwellS), &SetPosition, nodes.Get(1), p);
        }
        Simulator::Stop(Seconds(total + 1e-6));
        Simulator::Run();
        Simulator::Destroy();
        std::cerr << "sweep run " << firstRun + k << " done\n";
    }
    std::ofstream f(out);
    WriteSettingsHeader(f, s, "sweep", cmdline);
    f << "# backhaul (" << backhaul.x << "," << backhaul.y << ") at " << backhaulTxDbm
      << " dBm, fap (" << fap.x << "," << fap.y << "), FGW at " << s.txPowerDbm
      << " dBm from (" << start.x << "," << start.y << ") moving (" << step.x << "," << step.y
      << ") every " << dwellS << " s (MobilityModel::SetPosition), " << steps
      << " positions; two independent YansWifiChannels and flows: backhaul->FGW and FGW->FAP,"
      << " each " << s.offeredMbps << " Mbit/s offered, both starting at t=0\n";
    f << "# " << runs << " runs (RngSeed=1, RngRun=" << firstRun << ".." << firstRun + runs - 1
      << "); *_mbps = mean over runs of the bytes received in the bin, *_runK = run K;"
      << " snr_*_db: Friis CalcRxPower minus noise_dbm\n";
    f << "t_start_s,fgw_x_m,fgw_y_m,d_backhaul_m,d_fap_m,snr_backhaul_db,snr_fap_db,"
         "backhaul_mbps,fap_mbps";
    for (int k = 0; k < runs; ++k)
    {
        f << ",backhaul_mbps_run" << firstRun + k << ",fap_mbps_run" << firstRun + k;
    }
    f << "\n";
    for (int i = 0; i < nBins; ++i)
    {
        Vector p(start.x + i * step.x, start.y + i * step.y, start.z + i * step.z);
        double mb = 0.0;
        double mf = 0.0;
        for (int k = 0; k < runs; ++k)
        {
            mb += bh[k][i] / runs;
            mf += fp[k][i] / runs;
        }
        f << std::fixed << std::setprecision(2) << i * dwellS << "," << std::setprecision(1) << p.x
          << "," << p.y << "," << dist(p, backhaul) << "," << dist(p, fap) << ","
          << std::setprecision(3) << ComputedSnrDb(sb, dist(p, backhaul)) << ","
          << ComputedSnrDb(s, dist(p, fap)) << "," << mb << "," << mf;
        for (int k = 0; k < runs; ++k)
        {
            f << "," << bh[k][i] << "," << fp[k][i];
        }
        f << "\n";
    }
    std::cerr << "wrote " << out << "\n";
    return 0;
}

int
ModeSpeed(const LinkSettings& s, const std::vector<double>& distances, double seconds, uint32_t run)
{
    std::ostringstream json;
    json << "{\"ns3_version\": \"3.44\", \"seconds\": " << seconds << ", \"links\": [";
    for (size_t i = 0; i < distances.size(); ++i)
    {
        PointResult r = RunPoint(s, distances[i], 0.0, seconds, run);
        double mean = 0.0;
        for (double v : r.perSecondMbps)
        {
            mean += v / r.perSecondMbps.size();
        }
        double rate = r.simS / r.wallS;
        std::cout << "distance " << distances[i] << " m: " << mean << " Mbit/s delivered, "
                  << r.simS << " link-s in " << r.wallS << " wall-s = " << rate
                  << " link-s per wall-s\n";
        json << (i ? ", " : "") << "{\"distance_m\": " << distances[i]
             << ", \"mean_mbps\": " << mean << ", \"wall_s\": " << r.wallS
             << ", \"link_seconds_per_wall_second\": " << rate << "}";
    }
    json << "]}";
    std::cout << json.str() << std::endl;
    return 0;
}

/// Prints attribute defaults of the TypeIds that shape the link and values read off a built device.
int
ModeFacts(const LinkSettings& s)
{
    const std::vector<std::string> types = {"ns3::WifiPhy",
                                            "ns3::YansWifiPhy",
                                            "ns3::ThresholdPreambleDetectionModel",
                                            "ns3::FriisPropagationLossModel",
                                            "ns3::TableBasedErrorRateModel",
                                            "ns3::MinstrelHtWifiManager",
                                            "ns3::IdealWifiManager",
                                            "ns3::WifiRemoteStationManager",
                                            "ns3::WifiMac",
                                            "ns3::AdhocWifiMac",
                                            "ns3::Txop",
                                            "ns3::QosTxop",
                                            "ns3::WifiMacQueue",
                                            "ns3::HtConfiguration",
                                            "ns3::HtFrameExchangeManager",
                                            "ns3::QosFrameExchangeManager",
                                            "ns3::BlockAckManager",
                                            "ns3::MpduAggregator",
                                            "ns3::OnOffApplication",
                                            "ns3::ArpCache",
                                            "ns3::FqCoDelQueueDisc"};
    for (const auto& name : types)
    {
        TypeId tid;
        if (!TypeId::LookupByNameFailSafe(name, &tid))
        {
            std::cout << "[" << name << "] not registered\n";
            continue;
        }
        std::cout << "[" << name << "]\n";
        for (std::size_t i = 0; i < tid.GetAttributeN(); ++i)
        {
            TypeId::AttributeInformation info = tid.GetAttribute(i);
            std::string v = info.initialValue ? info.initialValue->SerializeToString(info.checker)
                                              : "?";
            std::cout << "  " << info.name << " = " << v << "\n";
        }
    }

    // Values of a built ad-hoc 802.11n device (they depend on standard and MAC type).
    Probe probe;
    TwoNode t = BuildTwoNode(s, 100.0, 0.0, 1.0, &probe);
    Ptr<WifiNetDevice> dev = DynamicCast<WifiNetDevice>(t.devices.Get(0));
    Ptr<WifiPhy> phy = dev->GetPhy();
    Ptr<WifiMac> mac = dev->GetMac();
    Ptr<QosTxop> be = mac->GetQosTxop(AC_BE);
    std::cout << "[built AdhocWifiMac 802.11n device]\n";
    std::cout << "  frequency_mhz = " << phy->GetFrequency() << "\n";
    std::cout << "  channel_number = " << +phy->GetChannelNumber() << "\n";
    std::cout << "  channel_width_mhz = " << phy->GetChannelWidth() << "\n";
    std::cout << "  slot_us = " << phy->GetSlot().GetMicroSeconds() << "\n";
    std::cout << "  sifs_us = " << phy->GetSifs().GetMicroSeconds() << "\n";
    std::cout << "  pifs_us = " << phy->GetPifs().GetMicroSeconds() << "\n";
    std::cout << "  ack_timeout_us = " << phy->GetSifs().GetMicroSeconds() << "+slot+ack (derived by FEM)\n";
    std::cout << "  be_cwmin = " << be->GetMinCw(0) << "\n";
    std::cout << "  be_cwmax = " << be->GetMaxCw(0) << "\n";
    std::cout << "  be_aifsn = " << +be->GetAifsn(0) << "\n";
    std::cout << "  be_txop_limit_us = " << be->GetTxopLimit(0).GetMicroSeconds() << "\n";
    std::cout << "  max_ppdu_time_ht_mf_us = " << GetPpduMaxTime(WIFI_PREAMBLE_HT_MF).GetMicroSeconds() << "\n";
    std::cout << "  max_psdu_size_ht = " << WifiPhy::GetMaxPsduSize(WIFI_MOD_CLASS_HT) << "\n";
    std::cout << "  noise_dbm_20mhz_nf7 = " << NoiseDbm(20e6, 7.0) << "\n";
    // Friis at tiny distances (ns-3 never returns more than tx power - MinLoss).
    for (double f : {2.412e9, 5.15e9})
    {
        LinkSettings near = s;
        near.friisFrequencyHz = f;
        near.txPowerDbm = 16.0206;
        for (double d : {0.0, 0.01, 0.1, 0.5, 1.0, 10.0})
        {
            std::cout << "  friis_" << f / 1e9 << "ghz_rx_dbm_at_" << d << "m_from_16.0206dbm = "
                      << ComputedSnrDb(near, d) + NoiseDbm(20e6, near.rxNoiseFigureDb) << "\n";
        }
    }
    std::cout << "  mpdu_buffer_size = " << mac->GetMpduBufferSize() << "\n";
    BooleanValue sgi;
    dev->GetHtConfiguration()->GetAttribute("ShortGuardIntervalSupported", sgi);
    std::cout << "  short_guard_interval_supported = " << sgi.Get() << "\n";
    // PPDU durations of a single 1400-byte-payload MPDU and of an ACK / BlockAck, per MCS.
    for (int mcs = 0; mcs <= 7; ++mcs)
    {
        WifiTxVector v;
        v.SetMode(HtPhy::GetHtMcs(mcs));
        v.SetPreambleType(WIFI_PREAMBLE_HT_MF);
        v.SetChannelWidth(20);
        v.SetGuardInterval(NanoSeconds(800));
        v.SetNss(1);
        std::cout << "  ht_mcs" << mcs << "_rate_mbps = " << HtPhy::GetHtMcs(mcs).GetDataRate(v) / 1e6
                  << "  ppdu_us(1500 B psdu) = "
                  << WifiPhy::CalculateTxDuration(1500, v, WIFI_PHY_BAND_2_4GHZ).GetMicroSeconds()
                  << "  ppdu_us(65535 B psdu) = "
                  << WifiPhy::CalculateTxDuration(65535, v, WIFI_PHY_BAND_2_4GHZ).GetMicroSeconds()
                  << "\n";
    }
    Simulator::Destroy();
    return 0;
}

std::vector<double>
ParseList(const std::string& text)
{
    std::vector<double> v;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ','))
    {
        if (!item.empty())
        {
            v.push_back(std::stod(item));
        }
    }
    return v;
}

Vector
ParseXy(const std::string& text)
{
    std::vector<double> v = ParseList(text);
    NS_ABORT_MSG_IF(v.size() != 2, "expected x,y but got " << text);
    return Vector(v[0], v[1], 0);
}


/// Dumps ns-3's error-rate models directly: PER of one chunk of `size` bytes of HT MCS k data
/// (20 MHz, 800 ns GI, 1 stream) against SNR, for both TableBased and Yans.
int
ModePer(double fromDb, double toDb, double stepDb, const std::string& sizes, const std::string& out,
        const std::string& cmdline)
{
    std::vector<double> sizeList = ParseList(sizes);
    Ptr<TableBasedErrorRateModel> table = CreateObject<TableBasedErrorRateModel>();
    Ptr<YansErrorRateModel> yans = CreateObject<YansErrorRateModel>();
    std::ofstream f(out);
    f << "# fgw-service ns-3 reference (tools/ns3/ns3_reference.cc), mode=per\n";
    f << "# ns-3 version: 3.44 (PyPI wheel ns3-3.44.post0), generated " << NowUtc() << "\n";
    f << "# command: " << cmdline << "\n";
    f << "# per = 1 - ErrorRateModel::GetChunkSuccessRate(HtMcsK, txVector, snr, 8*size_bytes) for"
         " the DATA field; txVector HT_MF, 20 MHz, 800 ns GI, Nss 1; snr is linear in the call,"
         " listed here in dB. TableBased SizeThreshold="
      << AttrDefault("ns3::TableBasedErrorRateModel", "SizeThreshold") << "\n";
    f << "# note: ns-3 also draws errors for the PHY headers (L-SIG, HT-SIG) with the same model;"
         " this file is the payload part only\n";
    f << "error_model,mcs,size_bytes,snr_db,per\n";
    int n = static_cast<int>(std::floor((toDb - fromDb) / stepDb + 1e-9)) + 1;
    for (const std::string name : {"table", "yans"})
    {
        Ptr<ErrorRateModel> model = (name == "table") ? Ptr<ErrorRateModel>(table)
                                                      : Ptr<ErrorRateModel>(yans);
        for (int mcs = 0; mcs <= 7; ++mcs)
        {
            WifiTxVector v;
            v.SetMode(HtPhy::GetHtMcs(mcs));
            v.SetPreambleType(WIFI_PREAMBLE_HT_MF);
            v.SetChannelWidth(20);
            v.SetGuardInterval(NanoSeconds(800));
            v.SetNss(1);
            for (double size : sizeList)
            {
                for (int i = 0; i < n; ++i)
                {
                    double snrDb = fromDb + i * stepDb;
                    double ok = model->GetChunkSuccessRate(v.GetMode(),
                                                           v,
                                                           std::pow(10.0, snrDb / 10.0),
                                                           static_cast<uint64_t>(size * 8));
                    f << name << "," << mcs << "," << size << "," << std::fixed
                      << std::setprecision(2) << snrDb << "," << std::scientific
                      << std::setprecision(6) << 1.0 - ok << std::defaultfloat << "\n";
                }
            }
        }
    }
    std::cerr << "wrote " << out << "\n";
    return 0;
}

/// A-MPDU aggregation at each constant HT MCS on a loss-free 10 m link: MPDUs per PPDU and the
/// goodput that ns-3's MAC reaches with that MCS (the MAC-efficiency golden numbers).
int
ModeAggregation(LinkSettings s, double warmupS, double seconds, const std::string& out,
                const std::string& cmdline)
{
    std::ostringstream body;
    for (int mcs = 0; mcs <= 7; ++mcs)
    {
        s.rateManager = "constant";
        s.constantMcs = mcs;
        RngSeedManager::SetSeed(1);
        RngSeedManager::SetRun(1);
        RngSeedManager::ResetNextStreamIndex();
        Probe probe;
        double stop = warmupS + seconds;
        TwoNode t = BuildTwoNode(s, 10.0, 0.0, stop + 1.0, &probe);
        std::vector<double> bins;
        SampleBins(t.sink, warmupS, 1.0, static_cast<int>(std::lround(seconds)), &bins);
        Simulator::Schedule(Seconds(warmupS), [&probe]() { probe.measuring = true; });
        Simulator::Stop(Seconds(stop + 1e-6));
        Simulator::Run();
        Simulator::Destroy();
        double mean = 0.0;
        for (double b : bins)
        {
            mean += b / bins.size();
        }
        WifiTxVector v;
        v.SetMode(HtPhy::GetHtMcs(mcs));
        v.SetPreambleType(WIFI_PREAMBLE_HT_MF);
        v.SetChannelWidth(20);
        v.SetGuardInterval(NanoSeconds(800));
        v.SetNss(1);
        double phyMbps = HtPhy::GetHtMcs(mcs).GetDataRate(v) / 1e6;
        body << mcs << "," << phyMbps << "," << std::fixed << std::setprecision(3)
             << static_cast<double>(probe.dataMpdusInPsdus) / probe.dataPsdus << ","
             << probe.maxMpdusInPsdu << ","
             << static_cast<double>(probe.dataPsduBytes) / probe.dataPsdus << ","
             << WifiPhy::CalculateTxDuration(
                    static_cast<uint32_t>(probe.dataPsduBytes / probe.dataPsdus), v,
                    WIFI_PHY_BAND_2_4GHZ).GetMicroSeconds()
             << "," << mean << ","
             << mean / phyMbps << std::defaultfloat << "\n";
        std::cerr << "MCS " << mcs << ": " << mean << " Mbit/s\n";
    }
    std::ofstream f(out);
    WriteSettingsHeader(f, s, "aggregation", cmdline);
    f << "# ConstantRateWifiManager DataMode=HtMcsK (K = the row's mcs; ControlMode left at its"
         " default), 10 m (no losses), warm-up "
      << warmupS << " s, " << seconds << " measured s; counts from the sender's PhyTxPsduBegin"
      << " (PSDUs holding QoS data; psdu bytes incl. MAC headers, FCS, A-MPDU delimiters and"
      << " padding); mean_ppdu_us = CalculateTxDuration of the mean PSDU size\n";
    f << "mcs,phy_rate_mbps,mean_mpdus_per_ppdu,max_mpdus_per_ppdu,mean_psdu_bytes,mean_ppdu_us,"
         "goodput_mbps,goodput_over_phy_rate\n";
    f << body.str();
    std::cerr << "wrote " << out << "\n";
    return 0;
}

/// A flight to replay (--mode=replay): every node's position at every sample, the links
/// between them with each end's transmit power, and how traffic crosses them.
struct Flight
{
    std::string traffic{"per_link"}; // per_link (one flow per link) | relayed (via link 0)
    double dtS{0.1};
    int nNodes{0};
    struct Hop
    {
        int src;
        int dst;
        double srcTxDbm;
        double dstTxDbm;
    };
    std::vector<Hop> links;
    std::vector<std::vector<Vector>> samples; // [sample][node]
};

/// Reads the replay file fgw-service writes (fgw_service/ns3_replay.py, `replay_input`):
/// `#` comments, then `traffic T`, `dt S`, `nodes N`, `links L`, L lines `link SRC DST SRC_DBM
/// DST_DBM`, `samples K`, then K lines of N positions `x y z`.
Flight
ReadFlight(const std::string& path)
{
    std::ifstream in(path);
    if (!in)
    {
        throw std::runtime_error("cannot open " + path);
    }
    std::stringstream clean;
    std::string line;
    while (std::getline(in, line))
    {
        if (!line.empty() && line[0] != '#')
        {
            clean << line << "\n";
        }
    }
    Flight f;
    std::string key;
    int nLinks = 0;
    int nSamples = 0;
    auto expect = [&clean, &key](const std::string& want) {
        if (!(clean >> key) || key != want)
        {
            throw std::runtime_error("expected '" + want + "', got '" + key + "'");
        }
    };
    expect("traffic");
    clean >> f.traffic;
    expect("dt");
    clean >> f.dtS;
    expect("nodes");
    clean >> f.nNodes;
    expect("links");
    clean >> nLinks;
    for (int i = 0; i < nLinks; ++i)
    {
        expect("link");
        Flight::Hop h{};
        clean >> h.src >> h.dst >> h.srcTxDbm >> h.dstTxDbm;
        if (!clean || h.src < 0 || h.dst < 0 || h.src >= f.nNodes || h.dst >= f.nNodes)
        {
            throw std::runtime_error("link " + std::to_string(i) + ": bad node index");
        }
        f.links.push_back(h);
    }
    expect("samples");
    clean >> nSamples;
    for (int k = 0; k < nSamples; ++k)
    {
        std::vector<Vector> at(f.nNodes);
        for (int n = 0; n < f.nNodes; ++n)
        {
            clean >> at[n].x >> at[n].y >> at[n].z;
        }
        if (!clean)
        {
            throw std::runtime_error("sample " + std::to_string(k) + ": expected " +
                                     std::to_string(3 * f.nNodes) + " numbers");
        }
        f.samples.push_back(at);
    }
    if (f.traffic != "per_link" && f.traffic != "relayed")
    {
        throw std::runtime_error("traffic must be per_link or relayed, not " + f.traffic);
    }
    if (!(f.dtS > 0) || f.links.empty() || f.samples.empty())
    {
        throw std::runtime_error("need dt > 0, at least one link and one sample");
    }
    if (f.traffic == "relayed")
    {
        for (size_t i = 1; i < f.links.size(); ++i)
        {
            if (f.links[i].src != f.links[0].dst)
            {
                throw std::runtime_error("relayed: every link after link 0 must start at link "
                                         "0's sink (the FGW)");
            }
        }
    }
    return f;
}

/// Replays a flown flight: every node moves as flown (MobilityModel::SetPosition at each
/// sample, sample k from t = k * dt), one independent YansWifiChannel per link (each end at
/// its own transmit power), ARP pre-filled. `per_link`: one saturated UDP flow per link, its
/// receiver's sink measured. `relayed`: one flow from link 0's source to the sink of each other
/// link, routed through link 0's sink with IP forwarding (Ipv4GlobalRoutingHelper); link 0's
/// throughput is what its sink received from it (MacRx, all flows), link k's is its flow's
/// end-to-end throughput at its sink. Per run and bin: Mbit/s and the sender's mean HT MCS.
int
ModeReplay(const LinkSettings& s,
           const std::string& replayFile,
           double binS,
           int runs,
           uint32_t firstRun,
           const std::string& out,
           const std::string& cmdline)
{
    Flight fl;
    try
    {
        fl = ReadFlight(replayFile);
    }
    catch (const std::exception& e)
    {
        std::cerr << "--replay=" << replayFile << ": " << e.what() << "\n";
        return 2;
    }
    const size_t nLinks = fl.links.size();
    const bool relayed = fl.traffic == "relayed";
    const double total = fl.samples.size() * fl.dtS;
    const int nBins = static_cast<int>(std::floor(total / binS + 1e-9));
    std::ostringstream body;
    double wallTotal = 0.0;
    for (int r = 0; r < runs; ++r)
    {
        const uint32_t run = firstRun + r;
        RngSeedManager::SetSeed(1);
        RngSeedManager::SetRun(run);
        RngSeedManager::ResetNextStreamIndex();
        NodeContainer nodes;
        nodes.Create(fl.nNodes);
        AddMobility(nodes, fl.samples.front());
        InternetStackHelper internet;
        internet.Install(nodes);
        Ipv4AddressHelper ipv4;
        std::vector<Ipv4InterfaceContainer> ifaces;
        std::vector<NetDeviceContainer> devs;
        for (size_t i = 0; i < nLinks; ++i)
        {
            const auto& h = fl.links[i];
            devs.push_back(MakeWifi(s, NodeContainer(nodes.Get(h.src), nodes.Get(h.dst)),
                                    {h.srcTxDbm, h.dstTxDbm}));
            std::string base = "10.1." + std::to_string(1 + i) + ".0";
            ipv4.SetBase(base.c_str(), "255.255.255.0");
            ifaces.push_back(ipv4.Assign(devs.back()));
        }
        if (relayed)
        {
            Ipv4GlobalRoutingHelper::PopulateRoutingTables();
        }
        NeighborCacheHelper neighbors;
        neighbors.PopulateNeighborCache();
        std::vector<Probe> probes(nLinks);
        for (size_t i = 0; i < nLinks; ++i)
        {
            probes[i].measuring = true;
            DynamicCast<WifiNetDevice>(devs[i].Get(0))->GetPhy()->TraceConnectWithoutContext(
                "PhyTxPsduBegin", MakeBoundCallback(&PsduTx, &probes[i]));
        }
        std::vector<std::vector<double>> bins(nLinks);
        auto fgwRx = std::make_shared<uint64_t>(0);
        for (size_t i = 0; i < nLinks; ++i)
        {
            const auto& h = fl.links[i];
            if (relayed && i == 0)
            {
                const uint32_t payload = s.payloadBytes;
                DynamicCast<WifiNetDevice>(devs[0].Get(1))->GetMac()->TraceConnectWithoutContext(
                    "MacRx",
                    Callback<void, Ptr<const Packet>>([fgwRx, payload](Ptr<const Packet> p) {
                        if (p->GetSize() >= payload)
                        {
                            *fgwRx += payload;
                        }
                    }));
                SampleCounter([fgwRx]() { return *fgwRx; }, 0.0, binS, nBins, &bins[0]);
                continue;
            }
            Ptr<Node> src = relayed ? nodes.Get(fl.links[0].src) : nodes.Get(h.src);
            Ptr<PacketSink> sink = AddFlow(s, src, nodes.Get(h.dst), ifaces[i].GetAddress(1),
                                           static_cast<uint16_t>(9 + i), 0.0, total + 1.0);
            SampleBins(sink, 0.0, binS, nBins, &bins[i]);
        }
        // mean HT MCS of the data MPDUs each link's sender transmitted in each bin
        auto mcs = std::make_shared<std::vector<std::vector<double>>>(
            nLinks, std::vector<double>(nBins, std::nan("")));
        auto prev = std::make_shared<std::vector<std::pair<double, double>>>(nLinks);
        for (int b = 0; b < nBins; ++b)
        {
            Simulator::Schedule(Seconds((b + 1) * binS), [&probes, mcs, prev, b, nLinks]() {
                for (size_t i = 0; i < nLinks; ++i)
                {
                    double weighted = 0.0;
                    double count = 0.0;
                    for (const auto& [m, n] : probes[i].mcsTx)
                    {
                        weighted += static_cast<double>(m) * n;
                        count += n;
                    }
                    auto& p = (*prev)[i];
                    if (count > p.second)
                    {
                        (*mcs)[i][b] = (weighted - p.first) / (count - p.second);
                    }
                    p = {weighted, count};
                }
            });
        }
        for (size_t k = 1; k < fl.samples.size(); ++k)
        {
            for (int n = 0; n < fl.nNodes; ++n)
            {
                const Vector& v = fl.samples[k][n];
                const Vector& was = fl.samples[k - 1][n];
                if (v.x != was.x || v.y != was.y || v.z != was.z)
                {
                    Simulator::Schedule(Seconds(k * fl.dtS), &SetPosition, nodes.Get(n), v);
                }
            }
        }
        Simulator::Stop(Seconds(nBins * binS + 1e-6));
        auto w0 = std::chrono::steady_clock::now();
        Simulator::Run();
        auto w1 = std::chrono::steady_clock::now();
        Simulator::Destroy();
        double wall = std::chrono::duration<double>(w1 - w0).count();
        wallTotal += wall;
        for (int b = 0; b < nBins; ++b)
        {
            body << run << "," << std::fixed << std::setprecision(2) << b * binS
                 << std::setprecision(3);
            for (size_t i = 0; i < nLinks; ++i)
            {
                body << "," << bins[i][b];
            }
            for (size_t i = 0; i < nLinks; ++i)
            {
                body << ",";
                if (!std::isnan((*mcs)[i][b]))
                {
                    body << (*mcs)[i][b];
                }
            }
            body << "\n";
        }
        std::cerr << "replay run " << run << " done in " << std::fixed << std::setprecision(1)
                  << wall
                  << " s\n";
    }
    std::ofstream f(out + ".tmp");
    WriteSettingsHeader(f, s, "replay", cmdline);
    f << "# flight " << replayFile << ": " << fl.nNodes << " nodes moving as flown"
      << " (MobilityModel::SetPosition, sample k at t = k * " << fl.dtS << " s), "
      << fl.samples.size() << " samples; traffic " << fl.traffic << "; links";
    for (size_t i = 0; i < nLinks; ++i)
    {
        const auto& h = fl.links[i];
        f << " " << i << ": node " << h.src << " (" << h.srcTxDbm << " dBm) -> node " << h.dst
          << " (" << h.dstTxDbm << " dBm);";
    }
    f << " one independent YansWifiChannel per link\n";
    f << "# " << (relayed ? "relayed: one UDP flow per link k >= 1 from link 0's source through"
                            " link 0's sink (IP forwarding), linkK_mbps = that flow at its sink;"
                            " link0_mbps = what link 0's sink received from it (all flows)"
                          : "per_link: one UDP flow per link, linkK_mbps at its sink")
      << "; " << s.offeredMbps << " Mbit/s offered per flow from t = 0; bins of " << binS
      << " s; linkK_mcs = mean HT MCS of the data MPDUs link K's sender transmitted in the bin"
      << " (empty: none)\n";
    f << "# " << runs << " runs (RngSeed=1, RngRun=" << firstRun << ".." << firstRun + runs - 1
      << "), wall " << std::fixed << std::setprecision(1) << wallTotal << " s\n";
    f << "run,t_start_s";
    for (size_t i = 0; i < nLinks; ++i)
    {
        f << ",link" << i << "_mbps";
    }
    for (size_t i = 0; i < nLinks; ++i)
    {
        f << ",link" << i << "_mcs";
    }
    f << "\n" << body.str();
    f.close();
    std::rename((out + ".tmp").c_str(), out.c_str());
    std::cerr << "wrote " << out << "\n";
    return 0;
}

} // namespace

int
main(int argc, char** argv)
{
    const std::string cmdline = JoinArgs(argc, argv);
    LinkSettings s;
    std::string mode = "curve";
    std::string out;
    double fromM = 25;
    double toM = 1600;
    double stepM = 25;
    double warmupS = 2;
    double seconds = 10;
    uint32_t run = 1;
    int runs = 1;
    double atS = 10;
    double binS = 0.1;
    std::string distances = "50,800";
    std::string fgw = "25,25;300,500;500,500;667,500";
    std::string backhaul = "0,500";
    std::string fap1 = "1000,1000";
    std::string fap2 = "1000,0";
    double backhaulTxDbm = std::nan("");
    std::string sweepStart = "25,25";
    std::string sweepStep = "25,25";
    int sweepSteps = 39;
    double dwellS = 1.0;
    double snrFromDb = -5;
    double snrToDb = 35;
    double snrStepDb = 0.5;
    std::string perSizes = "32,1200,1466";
    std::string pathText;
    double pathDtS = 0.1;
    std::string replayFile;

    CommandLine cmd(__FILE__);
    cmd.AddValue("mode", "curve | step | relay | sweep | replay | speed | facts | per | aggregation", mode);
    cmd.AddValue("out", "output CSV path (curve, step, relay)", out);
    cmd.AddValue("txPowerDbm", "transmit power (TxPowerStart = TxPowerEnd), dBm", s.txPowerDbm);
    cmd.AddValue("friisFrequencyHz", "FriisPropagationLossModel Frequency, Hz", s.friisFrequencyHz);
    cmd.AddValue("minRssiDbm", "ThresholdPreambleDetectionModel MinimumRssi in dBm, or none", s.minRssiDbm);
    cmd.AddValue("preambleThresholdDb", "ThresholdPreambleDetectionModel Threshold, dB", s.preambleThresholdDb);
    cmd.AddValue("rxNoiseFigureDb", "RxNoiseFigure, dB", s.rxNoiseFigureDb);
    cmd.AddValue("rateManager", "minstrel-ht | ideal | constant", s.rateManager);
    cmd.AddValue("constantMcs", "HT MCS for rateManager=constant", s.constantMcs);
    cmd.AddValue("errorModel", "table | yans", s.errorModel);
    cmd.AddValue("offeredMbps", "offered UDP load per flow, Mbit/s", s.offeredMbps);
    cmd.AddValue("payloadBytes", "UDP payload per packet, bytes", s.payloadBytes);
    cmd.AddValue("app", "onoff | udpclient", s.app);
    cmd.AddValue("fromM", "curve: first distance / step: distance before the step, m", fromM);
    cmd.AddValue("toM", "curve: last distance / step: distance after the step, m", toM);
    cmd.AddValue("stepM", "curve: distance step, m", stepM);
    cmd.AddValue("warmupS", "curve/relay: unmeasured seconds before the measured ones", warmupS);
    cmd.AddValue("seconds", "measured seconds (curve, relay, speed) or total seconds (step)", seconds);
    cmd.AddValue("run", "RngRun (first run for step)", run);
    cmd.AddValue("runs", "step, sweep, replay: number of runs; relay: runs per FGW position", runs);
    cmd.AddValue("atS", "step: time of the step, s", atS);
    cmd.AddValue("binS", "step: bin width, s", binS);
    cmd.AddValue("path", "step: a flown distance t_s:distance_m,... instead of fromM/toM/atS", pathText);
    cmd.AddValue("pathDtS", "step: how often the path's distance is set, s", pathDtS);
    cmd.AddValue("replay", "replay: the flight file (nodes' positions per sample, links)",
                 replayFile);
    cmd.AddValue("distances", "speed: comma-separated distances, m", distances);
    cmd.AddValue("fgw", "relay: FGW positions x,y;x,y;...", fgw);
    cmd.AddValue("backhaul", "relay/sweep: backhaul position x,y", backhaul);
    cmd.AddValue("fap1", "relay: FAP1 position x,y (sweep: the FAP)", fap1);
    cmd.AddValue("fap2", "relay: FAP2 position x,y, or none (one FAP: a chain)", fap2);
    cmd.AddValue("backhaulTxPowerDbm", "relay: backhaul tx power (default: txPowerDbm)", backhaulTxDbm);
    cmd.AddValue("sweepStart", "sweep: first FGW position x,y", sweepStart);
    cmd.AddValue("sweepStep", "sweep: FGW displacement per dwell x,y", sweepStep);
    cmd.AddValue("sweepSteps", "sweep: number of FGW positions", sweepSteps);
    cmd.AddValue("dwellS", "sweep: seconds at each position (and bin width)", dwellS);
    cmd.AddValue("snrFromDb", "per: first SNR, dB", snrFromDb);
    cmd.AddValue("snrToDb", "per: last SNR, dB", snrToDb);
    cmd.AddValue("snrStepDb", "per: SNR step, dB", snrStepDb);
    cmd.AddValue("sizes", "per: comma-separated chunk sizes, bytes", perSizes);
    cmd.Parse(argc, argv);

    if (s.minRssiDbm != "none")
    {
        (void)std::stod(s.minRssiDbm); // fails loudly on a malformed value
    }
    if (mode != "speed" && mode != "facts" && out.empty())
    {
        std::cerr << "--out is required for mode " << mode << "\n";
        return 2;
    }
    if (mode == "curve")
    {
        return ModeCurve(s, fromM, toM, stepM, warmupS, seconds, run, out, cmdline);
    }
    if (mode == "step")
    {
        std::vector<std::pair<double, double>> path;
        try
        {
            path = ParsePath(pathText);
        }
        catch (const std::exception& e)
        {
            std::cerr << "--path: cannot read '" << pathText << "' (" << e.what()
                      << "); expected t_s:distance_m,t_s:distance_m,...\n";
            return 2;
        }
        if (!(pathDtS > 0))
        {
            std::cerr << "--pathDtS must be > 0, not " << pathDtS << "\n";
            return 2;
        }
        return ModeStep(s, fromM, toM, atS, seconds, binS, runs, run, path, pathDtS, out,
                        cmdline);
    }
    if (mode == "relay")
    {
        std::vector<Vector> positions;
        std::stringstream ss(fgw);
        std::string item;
        while (std::getline(ss, item, ';'))
        {
            positions.push_back(ParseXy(item));
        }
        double bh = std::isnan(backhaulTxDbm) ? s.txPowerDbm : backhaulTxDbm;
        std::vector<Vector> faps = {ParseXy(fap1)};
        if (fap2 != "none")
        {
            faps.push_back(ParseXy(fap2));
        }
        return ModeRelay(s, positions, ParseXy(backhaul), faps, bh, warmupS, seconds, run,
                         std::max(1, runs), out, cmdline);
    }
    if (mode == "sweep")
    {
        double bh = std::isnan(backhaulTxDbm) ? s.txPowerDbm : backhaulTxDbm;
        return ModeSweep(s, ParseXy(backhaul), ParseXy(fap1), ParseXy(sweepStart),
                         ParseXy(sweepStep), sweepSteps, dwellS, bh, runs, run, out, cmdline);
    }
    if (mode == "replay")
    {
        return ModeReplay(s, replayFile, binS, runs, run, out, cmdline);
    }
    if (mode == "speed")
    {
        return ModeSpeed(s, ParseList(distances), seconds, run);
    }
    if (mode == "facts")
    {
        return ModeFacts(s);
    }
    if (mode == "per")
    {
        return ModePer(snrFromDb, snrToDb, snrStepDb, perSizes, out, cmdline);
    }
    if (mode == "aggregation")
    {
        return ModeAggregation(s, warmupS, seconds, out, cmdline);
    }
    std::cerr << "--mode must be curve, step, relay, sweep, replay, speed, facts, per or aggregation, not " << mode << "\n";
    return 2;
}
